#![doc = include_str!("../README.md")]

pub mod baseline;
pub mod body;
pub mod error;
pub mod eval;
pub mod filter;
pub mod gauss_newton;
pub mod icp;
pub mod likelihood;
pub mod projective;
pub mod sim;

pub use baseline::{Condensation, CondensationParams};
pub use body::{ArticulatedBody, BodyWorkspace, Column};
pub use error::{Error, Result};
pub use filter::{Gepf, GepfEstimate, GepfParams, Hypothesis};
pub use gauss_newton::{Correspondence, GaussNewton, GnParams, GnReport, Moments};
pub use icp::{GradientTracker, IcpParams, TrackReport};
pub use likelihood::{CellObservation, DepthLikelihood, DepthLikelihoodParams, LikelihoodScratch};
pub use projective::{ProjectiveAssociation, ProjectiveParams, ProjectiveScratch};
pub use sim::{DepthFrame, DepthParams, DepthSensor};
