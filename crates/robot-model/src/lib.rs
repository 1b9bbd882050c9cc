#![doc = include_str!("../README.md")]

pub mod error;
pub mod ik;
pub mod kinematics;
pub mod model;
pub mod render;
pub mod retarget;
pub mod shapes;

pub use error::{Error, Result};
pub use ik::{IkParams, IkSolution, IkSolver, IkTarget, Posture};
pub use kinematics::{Frame, State};
pub use model::{
    joint_motion, AttachedPoint, Geometry, Joint, JointDesc, JointKind, JointType, Limits, Link,
    LinkDesc, LinkShape, Mimic, Model,
};
pub use render::{ObjectShape, PixelRect, Renderer, Scene, SceneObject, ViewBuffers};
pub use retarget::{
    place_configuration, BaseMode, LandmarkPoint, RetargetParams, Retargeted, Retargeter,
};
pub use shapes::{
    BodyShape, BodyShapes, LocalSample, Primitive, ShapePoses, SurfacePoint, SurfaceSample,
};
