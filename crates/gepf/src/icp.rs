//! Iterative closest points with Gauss-Newton ("gradient tracking", §4.1): for every
//! observed 3-D point the closest point on the posed model's link shapes (boxes,
//! capsules, spheres, cylinders; exact projections by `robot-model`'s
//! [`robot_model::BodyShapes::closest_point`]) makes a correspondence, Gauss-Newton
//! ([`crate::gauss_newton`]) converges on them, and the correspondences are sought
//! again, 2–3 times (the paper: "the gain in more than 3 ICP iterations is very
//! small").
//!
//! The paper matches to the closest *visible* model point of a rendered model. With
//! exact closest points on the shapes, an observed point on a surface facing the camera
//! is nearest to that surface, not to the hidden back of another limb, so visibility
//! is implicit; observed points farther than [`IcpParams::max_distance_m`] from the
//! model get no correspondence (off by default, as in the paper).

use crate::body::{ArticulatedBody, BodyWorkspace};
use crate::error::{Error, Result};
use crate::gauss_newton::{Correspondence, GaussNewton, GnParams, GnReport, Moments};
use crate::projective::{ProjectiveAssociation, ProjectiveScratch};
use nalgebra::Point3;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Settings of [`GradientTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct IcpParams {
    /// Correspondence rounds (the paper: 2 or 3).
    pub rounds: usize,
    /// Observed points farther than this from every shape get no correspondence
    /// (m; infinite = off, the paper's setting).
    pub max_distance_m: f64,
    /// The Gauss-Newton solver of each round.
    pub gn: GnParams,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            rounds: 3,
            max_distance_m: f64::INFINITY,
            gn: GnParams::default(),
        }
    }
}

impl IcpParams {
    /// [`Error::InvalidParameter`] for zero rounds, a NaN or negative distance, or bad
    /// Gauss-Newton settings.
    pub fn check(&self) -> Result<()> {
        if self.rounds == 0 {
            return Err(Error::InvalidParameter {
                name: "rounds",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.max_distance_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "max_distance_m",
                value: self.max_distance_m,
                reason: "must be non-negative (infinite: no gate)",
            });
        }
        self.gn.check()
    }
}

/// What one [`GradientTracker::track`] did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrackReport {
    /// Per round: the Gauss-Newton report.
    pub rounds: Vec<GnReport>,
    /// Correspondences of the last round.
    pub correspondences: usize,
    /// Mean squared residual of the last round's correspondences at the returned pose
    /// (m²): `Σ |r_i|² / n`.
    pub mean_sq_residual: f64,
}

/// Checks a point cloud: not empty, every coordinate finite.
///
/// # Errors
/// [`Error::Empty`], [`Error::NonFinite`].
pub fn check_points(points: &[Point3<f64>]) -> Result<()> {
    if points.is_empty() {
        return Err(Error::Empty {
            what: "observed point cloud",
        });
    }
    for (i, p) in points.iter().enumerate() {
        if let Some(v) = p.iter().copied().find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "observed point",
                index: i,
                value: v,
            });
        }
    }
    Ok(())
}

/// Closest-point correspondences of `points` to the model posed in `ws` into `out`
/// (cleared first); points farther than `max_distance_m` from every shape are left out.
pub fn correspondences(
    body: &ArticulatedBody,
    ws: &BodyWorkspace,
    points: &[Point3<f64>],
    max_distance_m: f64,
    out: &mut Vec<Correspondence>,
) {
    out.clear();
    for p in points {
        let Some(s) = body.shapes().closest_point(ws.shape_poses(), p) else {
            continue;
        };
        if !(s.distance.abs() <= max_distance_m) {
            continue;
        }
        let Some(pose) = ws.state().link_pose(s.link) else {
            continue;
        };
        out.push(Correspondence {
            link: s.link,
            local: pose.inverse_transform_point(&s.point),
            observed: *p,
        });
    }
}

/// Gradient tracking (module docs) with reusable buffers; one per thread.
#[derive(Debug, Clone)]
pub struct GradientTracker {
    params: IcpParams,
    gn: GaussNewton,
    ws: BodyWorkspace,
    pairs: Vec<Correspondence>,
    projective: Option<(Arc<ProjectiveAssociation>, ProjectiveScratch)>,
}

impl GradientTracker {
    /// A tracker for `body`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings.
    pub fn new(body: &ArticulatedBody, params: IcpParams) -> Result<Self> {
        params.check()?;
        Ok(Self {
            params,
            gn: GaussNewton::new(body, params.gn)?,
            ws: body.new_workspace(),
            pairs: Vec::new(),
            projective: None,
        })
    }

    /// Matches the observed points by projective association along the camera's rays
    /// ([`crate::projective`], beyond the paper) instead of the closest points on the
    /// shapes (`None`: closest points, the default).
    ///
    /// # Errors
    /// [`Error::Model`] if the association was built for a model with another number
    /// of DOF.
    pub fn set_projective(&mut self, association: Option<ProjectiveAssociation>) -> Result<()> {
        if let Some(a) = &association {
            if a.model().dof() != self.gn.fixed().len() {
                return Err(Error::Model {
                    reason: format!(
                        "projective association for a model with {} DOF, the tracker has {}",
                        a.model().dof(),
                        self.gn.fixed().len()
                    ),
                });
            }
        }
        self.projective = association.map(|a| {
            let scratch = a.scratch();
            (Arc::new(a), scratch)
        });
        Ok(())
    }

    /// The settings.
    pub fn params(&self) -> &IcpParams {
        &self.params
    }

    /// Holds update parameters fixed ([`GaussNewton::set_fixed`]).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for an index beyond the update length.
    pub fn set_fixed(&mut self, fixed: &[usize]) -> Result<()> {
        self.gn.set_fixed(fixed)
    }

    /// Which update parameters are held fixed.
    pub fn fixed(&self) -> &[bool] {
        self.gn.fixed()
    }

    /// Weighs the residuals by `metric` ([`GaussNewton::set_metric`]); the reports'
    /// costs and mean squared residuals are then in that metric.
    ///
    /// # Errors
    /// As [`GaussNewton::set_metric`].
    pub fn set_metric(&mut self, metric: Option<nalgebra::Matrix3<f64>>) -> Result<()> {
        self.gn.set_metric(metric)
    }

    /// The workspace with the pose of the last [`GradientTracker::track`].
    pub fn workspace(&self) -> &BodyWorkspace {
        &self.ws
    }

    /// Refines configuration `q` (in place) on the observed `points` by
    /// [`IcpParams::rounds`] rounds of closest points and Gauss-Newton.
    ///
    /// # Errors
    /// [`Error::Empty`] / [`Error::NonFinite`] for a bad point cloud, [`Error::Empty`]
    /// if no point gets a correspondence; kinematics errors for a bad `q`.
    pub fn track(
        &mut self,
        body: &ArticulatedBody,
        points: &[Point3<f64>],
        q: &mut [f64],
    ) -> Result<TrackReport> {
        check_points(points)?;
        self.track_checked(body, points, q)
    }

    /// [`GradientTracker::track`] on a point cloud already checked with
    /// [`check_points`] (the particle filter checks once per frame).
    pub(crate) fn track_checked(
        &mut self,
        body: &ArticulatedBody,
        points: &[Point3<f64>],
        q: &mut [f64],
    ) -> Result<TrackReport> {
        let mut rounds = Vec::with_capacity(self.params.rounds);
        let mut last_cost = 0.0;
        for _ in 0..self.params.rounds {
            body.pose(q, &mut self.ws)?;
            match &mut self.projective {
                Some((a, scratch)) => {
                    a.correspondences(body, &self.ws, points, scratch, &mut self.pairs)?;
                }
                None => correspondences(
                    body,
                    &self.ws,
                    points,
                    self.params.max_distance_m,
                    &mut self.pairs,
                ),
            }
            let moments = Moments::new(&self.pairs, body.model().links().len())?;
            let report = self.gn.solve(body, &moments, q, &mut self.ws)?;
            last_cost = report.final_cost;
            rounds.push(report);
        }
        let n = self.pairs.len();
        Ok(TrackReport {
            rounds,
            correspondences: n,
            mean_sq_residual: last_cost / n.max(1) as f64,
        })
    }
}
