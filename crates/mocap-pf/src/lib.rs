#![doc = include_str!("../README.md")]

pub mod blobs;
pub mod cue_study;
pub mod cues;
pub mod error;
pub mod eval;
pub mod filter;
pub mod image;
pub mod model;
pub mod motion;
pub mod online;
pub mod overlay;
pub mod sim;

pub use blobs::{
    BlobExtractor, BlobParams, BlobTracker, BodyPart, StereoBlobParams, StereoBlobTracker,
};
pub use cues::{CueParams, EdgeForm, MapRef};
pub use error::{Error, Result};
pub use filter::{
    CueSet, Estimate, FilterParams, NoiseParams, Observation, ParticleFilter, Prior,
    ViewObservation,
};
pub use image::{FloatImage, GrayImage, HsvImage, HsvInterval, Pipeline, PipelineParams, RgbImage};
pub use model::{CameraView, UpperBody};
pub use online::{FrameOutput, FrameStep, OnlineTracker};
