#![doc = include_str!("../README.md")]

pub mod error;
pub mod scene;
pub mod track;

pub use error::{Error, Result};
pub use scene::{generator_params, EventTruth, PointingEvent, Scene, SceneParams};
pub use track::{track_scene, Tracked, TrackedFrame, TrackerSetup};
