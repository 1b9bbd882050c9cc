#![doc = include_str!("../README.md")]

pub mod align;
pub mod camera;
pub mod error;
pub mod gaussian;
pub mod mcap_io;
pub mod motion_clip;
pub mod rng;
pub mod trajectory;

pub use align::{
    needleman_wunsch, needleman_wunsch_by, needleman_wunsch_eq, needleman_wunsch_matrix, Dtw,
    DtwPath, DtwStep, NwAlignment, NwOp, NwParams, StepPattern,
};
pub use camera::{line_distance, skew, Camera, Intrinsics, StereoRig};
pub use error::{Error, Result};
pub use gaussian::{log_sum_exp, regularize_covariance, Gaussian, Regularization};
pub use mcap_io::{McapReader, McapWriter};
pub use motion_clip::{
    ClipFrame, ClipOptions, Landmark, Landmarks, LimbOffsets, LimbRotations, LoopMode, MotionClip,
    Skeleton,
};
pub use rng::{item_rng, item_seed, rng_from_seed, OacRng};
pub use trajectory::{LabelSequence, MarkerSet, TimeNormalized, Trajectory};
