#![doc = include_str!("../README.md")]

pub mod error;
pub mod log;
pub mod pipeline;
pub mod recognize;
pub mod robot;
pub mod scene;
pub mod track;

pub use error::{Error, Result};
pub use log::McapLog;
pub use pipeline::{
    goal_grid, match_detections, Demo, DemoConfig, DemoRun, EventOutcome, FrameRecord, Outcome,
    RobotMove, ROBOT_REGION,
};
pub use recognize::{
    point_track, tracked_features, Detection, Detector, Features, HandPoint, PointingRecognizer,
    PositionRule, RecognizerParams, WindowScore,
};
pub use robot::{example_movement, grasp_point, Reach, ReachLibrary, RobotParams};
pub use scene::{generator_params, random_events, EventTruth, PointingEvent, Scene, SceneParams};
pub use track::{track_scene, Tracked, TrackedFrame, TrackerSetup};
