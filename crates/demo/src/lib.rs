#![doc = include_str!("../README.md")]

pub mod error;
pub mod recognize;
pub mod robot;
pub mod scene;
pub mod track;

pub use error::{Error, Result};
pub use recognize::{Detection, Features, PointingRecognizer, RecognizerParams, WindowScore};
pub use robot::{example_movement, grasp_point, Reach, ReachLibrary, RobotParams};
pub use scene::{generator_params, EventTruth, PointingEvent, Scene, SceneParams};
pub use track::{track_scene, Tracked, TrackedFrame, TrackerSetup};
