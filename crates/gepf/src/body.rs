//! Articulated body motion (§3 of Grest & Krüger 2007): the point transformation
//! `m(θ, p)` of eq. 1 as a chain of rotations about known axes `(ω_j, q_j)` plus the
//! 6-DOF global pose, and its Jacobian with the derivatives at zero of eq. 2.
//!
//! The kinematics are `robot-model`'s: an [`ArticulatedBody`] wraps a URDF
//! [`Model`] with a floating base (its six DOFs `base_tx … base_rx`) and its link
//! shapes ([`BodyShapes`]). Forward kinematics, joint frames and shape poses come from
//! `robot-model`; this module adds the paper's **relative parameterisation**:
//!
//! - a pose update is `δ = (δt, δω, δθ_1 … δθ_p)` (the columns of eq. 1): a world-frame
//!   translation `δt` of the base, a world-frame rotation vector `δω` of the base about
//!   its own origin `c`, and increments of the `p` joint angles;
//! - the Jacobian of a point `p` (world frame) on link `L` at the current pose is
//!   `∂m/∂δt = I`, `∂m/∂δω_k = e_k × (p − c)` and, for every joint `j` between `L` and
//!   the base, `∂m/∂δθ_j = ω_j × (p − q_j)` (eq. 2) with the joint's axis `ω_j` and a
//!   point on it `q_j` in world coordinates; 0 for joints not on the chain;
//! - [`ArticulatedBody::apply`] composes an update into a configuration: the base's
//!   world pose becomes `T(δt) · R_c(δω) · B` (so its rotation is `exp(δω) R` and its
//!   translation `t + δt`), converted back to the URDF's intrinsic z-y-x angles with the
//!   branch nearest the previous angles; the joint angles add `δθ` and are clamped to
//!   their limits.
//!
//! The derivatives at zero of eq. 2 hold because every update is relative to the
//! current pose and all axes and points are in world coordinates, as the paper says;
//! the Euler angles of the base are never differentiated, so there is no gimbal lock
//! in the Jacobian.
//!
//! Columns are affine in the point: a translation column is a constant vector, a
//! rotation column is `a × (p − o)`. [`ArticulatedBody::link_columns`] gives them per
//! link in that form, which the Gauss-Newton step ([`crate::gauss_newton`]) sums over
//! all of a link's points at once from the points' moments.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use robot_model::{BodyShapes, JointKind, Model, ShapePoses, State};

/// The embedded 24-DOF full-body model (`datasets/models/human_full_body.urdf`).
pub const FULL_BODY_URDF: &str = include_str!("../../../datasets/models/human_full_body.urdf");

/// The embedded 18-DOF upper-body model (`datasets/models/human_upper_body.urdf`).
pub const UPPER_BODY_URDF: &str = include_str!("../../../datasets/models/human_upper_body.urdf");

/// Parameters of the base in an update vector: `δt_x, δt_y, δt_z, δω_x, δω_y, δω_z`.
pub const BASE_PARAMS: usize = 6;

/// One column of a link's Jacobian, affine in the point `p` (world frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Column {
    /// `∂m/∂δ = v` for every point (a translation).
    Constant(Vector3<f64>),
    /// `∂m/∂δ = axis × (p − origin)` (a rotation about a world axis through `origin`,
    /// eq. 2), scaled by the joint's mimic gain.
    Rotation {
        /// The axis (unit for a joint; times the mimic multiplier for a mimic joint).
        axis: Vector3<f64>,
        /// A point on the axis (world frame).
        origin: Point3<f64>,
    },
}

impl Column {
    /// The column's value at world point `p`.
    #[inline]
    pub fn at(&self, p: &Point3<f64>) -> Vector3<f64> {
        match self {
            Column::Constant(v) => *v,
            Column::Rotation { axis, origin } => axis.cross(&(p - origin)),
        }
    }
}

/// A joint on a link's chain: which update parameter it drives.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ChainJoint {
    /// Index in the update vector (≥ [`BASE_PARAMS`]).
    param: usize,
    /// Joint index in the model.
    joint: usize,
    /// Mimic multiplier (1 for an active joint).
    gain: f64,
}

/// A body model with a floating base, in the paper's relative parameterisation
/// (module docs).
#[derive(Debug, Clone)]
pub struct ArticulatedBody {
    model: Model,
    shapes: BodyShapes,
    /// Configuration indices of the base: tx, ty, tz, rz, ry, rx.
    base_dofs: [usize; 6],
    /// The base's `_tx` joint (its frame is the base's reference frame).
    base_joint: usize,
    /// The link the base moves (child of the `_rx` joint).
    base_link: usize,
    /// Configuration index of update parameter `BASE_PARAMS + i`.
    joint_dofs: Vec<usize>,
    /// Per link: the joints between it and the base.
    chains: Vec<Vec<ChainJoint>>,
    /// Per configuration index: limits (`±∞` for continuous joints and the base).
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// World pose of the base's reference frame (the `_tx` joint's frame; no DOF lies
    /// above the base, so it is constant).
    base_frame: Isometry3<f64>,
}

/// Per-pose state of an [`ArticulatedBody`]: kinematics and shape poses.
#[derive(Debug, Clone)]
pub struct BodyWorkspace {
    state: State,
    poses: ShapePoses,
}

impl BodyWorkspace {
    /// The kinematic state of the last [`ArticulatedBody::pose`].
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The shape poses of the last [`ArticulatedBody::pose`].
    pub fn shape_poses(&self) -> &ShapePoses {
        &self.poses
    }
}

impl ArticulatedBody {
    /// The 24-DOF full-body model of the paper's §6 (3 per shoulder and hip, elbows,
    /// knees, ankles, and the 6-DOF base).
    ///
    /// # Errors
    /// Model errors; none for the embedded URDF.
    pub fn full_body() -> Result<Self> {
        Self::new(Model::from_urdf_str(FULL_BODY_URDF)?)
    }

    /// The 18-DOF upper-body model (the arm experiment of §5 uses its right arm).
    ///
    /// # Errors
    /// Model errors; none for the embedded URDF.
    pub fn upper_body() -> Result<Self> {
        Self::new(Model::from_urdf_str(UPPER_BODY_URDF)?)
    }

    /// Wraps a model whose base is a URDF `floating` joint (expanded by `robot-model`
    /// into the six joints `<name>_tx, _ty, _tz, _rz, _ry, _rx`) and which has link
    /// shapes.
    ///
    /// # Errors
    /// [`Error::Model`] without such a base or without shapes; [`Error::Robot`] for
    /// invalid shapes.
    pub fn new(model: Model) -> Result<Self> {
        const SUFFIXES: [&str; 6] = ["_tx", "_ty", "_tz", "_rz", "_ry", "_rx"];
        let joints = model.joints();
        let base_joint = joints
            .iter()
            .enumerate()
            .position(|(j, joint)| {
                joint.name.ends_with("_tx")
                    && SUFFIXES.iter().enumerate().all(|(k, suffix)| {
                        joints.get(j + k).is_some_and(|jk| {
                            jk.dof.is_some()
                                && jk.name.ends_with(suffix)
                                && jk.name[..jk.name.len() - 3]
                                    == joint.name[..joint.name.len() - 3]
                                && (k == 0 || jk.parent == joints[j + k - 1].child)
                        })
                    })
            })
            .ok_or_else(|| Error::Model {
                reason: format!(
                    "model `{}` has no floating base (joints <name>_tx … _rx)",
                    model.name()
                ),
            })?;
        let mut base_dofs = [0; 6];
        for (k, slot) in base_dofs.iter_mut().enumerate() {
            *slot = joints[base_joint + k].dof.ok_or_else(|| Error::Model {
                reason: "floating base joint without a DOF".into(),
            })?;
        }
        let base_link = joints[base_joint + 5].child;
        let joint_dofs: Vec<usize> = (0..model.dof())
            .filter(|k| !base_dofs.contains(k))
            .collect();
        let param_of = |dof: usize| {
            joint_dofs
                .iter()
                .position(|&d| d == dof)
                .map(|i| BASE_PARAMS + i)
        };
        let base_joints = base_joint..base_joint + 6;
        let mut chains = Vec::with_capacity(model.links().len());
        for link in 0..model.links().len() {
            let mut chain = Vec::new();
            let mut l = link;
            while let Some(j) = model.links()[l].parent_joint {
                if base_joints.contains(&j) {
                    break;
                }
                let joint = &joints[j];
                let (dof, gain) = match (joint.dof, joint.mimic) {
                    (Some(k), _) => (Some(k), 1.0),
                    (None, Some(m)) => (joints[m.source].dof, m.multiplier),
                    (None, None) => (None, 0.0),
                };
                if let (Some(param), true) = (dof.and_then(param_of), joint.kind.is_moving()) {
                    chain.push(ChainJoint {
                        param,
                        joint: j,
                        gain,
                    });
                }
                l = joint.parent;
            }
            chains.push(chain);
        }
        let shapes = BodyShapes::new(&model)?;
        if shapes.shape_count() == 0 {
            return Err(Error::Model {
                reason: format!("model `{}` has no collision shapes", model.name()),
            });
        }
        let (mut lower, mut upper) = (
            vec![f64::NEG_INFINITY; model.dof()],
            vec![f64::INFINITY; model.dof()],
        );
        for k in 0..model.dof() {
            if base_dofs.contains(&k) {
                continue;
            }
            if let Some(l) = model.dof_limits(k) {
                lower[k] = l.lower;
                upper[k] = l.upper;
            }
        }
        let mut state = model.new_state();
        model.forward(&model.neutral_configuration(), &mut state)?;
        let base_frame = state
            .joint_frame(base_joint)
            .copied()
            .unwrap_or_else(Isometry3::identity);
        Ok(Self {
            model,
            shapes,
            base_dofs,
            base_joint,
            base_link,
            joint_dofs,
            chains,
            lower,
            upper,
            base_frame,
        })
    }

    /// The kinematic model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The link shapes.
    pub fn shapes(&self) -> &BodyShapes {
        &self.shapes
    }

    /// Degrees of freedom (= configuration and update length): 24 for
    /// [`ArticulatedBody::full_body`].
    pub fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Configuration indices of the base's `tx, ty, tz, rz, ry, rx`.
    pub fn base_dofs(&self) -> [usize; 6] {
        self.base_dofs
    }

    /// Configuration indices of the joint angles, in update order: update parameter
    /// `BASE_PARAMS + i` drives configuration entry `joint_dofs()[i]`.
    pub fn joint_dofs(&self) -> &[usize] {
        &self.joint_dofs
    }

    /// The link the base moves (the pelvis of the full body).
    pub fn base_link(&self) -> usize {
        self.base_link
    }

    /// Lower and upper limits per configuration entry (infinite for the base and for
    /// continuous joints).
    pub fn limits(&self) -> (&[f64], &[f64]) {
        (&self.lower, &self.upper)
    }

    /// The base's world pose `B = F · T(t) · R_z R_y R_x` for configuration `q` (`F`:
    /// the floating joint's frame), without forward kinematics of the limbs.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for a configuration of the wrong length.
    pub fn base_pose(&self, q: &[f64]) -> Result<Isometry3<f64>> {
        if q.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: "configuration",
                expected: self.dof(),
                got: q.len(),
            });
        }
        let [tx, ty, tz, rz, ry, rx] = self.base_dofs;
        Ok(self.base_frame
            * Isometry3::from_parts(
                Translation3::new(q[tx], q[ty], q[tz]),
                UnitQuaternion::from_rotation_matrix(&rotation_zyx(q[rz], q[ry], q[rx])),
            ))
    }

    /// The update (module docs) that takes configuration `from` to `to`: base
    /// `δt = t_to − t_from`, `δω = log(R_to R_fromᵀ)`, joints `θ_to − θ_from`; into
    /// `out` (length [`ArticulatedBody::dof`]). For configurations within the joint
    /// limits, `apply(from, difference(to, from))` gives `to`.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for vectors of the wrong length.
    pub fn difference(&self, to: &[f64], from: &[f64], out: &mut [f64]) -> Result<()> {
        if out.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: "update",
                expected: self.dof(),
                got: out.len(),
            });
        }
        let (a, b) = (self.base_pose(to)?, self.base_pose(from)?);
        let dt = a.translation.vector - b.translation.vector;
        let dw = (a.rotation * b.rotation.inverse()).scaled_axis();
        out[..3].copy_from_slice(dt.as_slice());
        out[3..6].copy_from_slice(dw.as_slice());
        for (i, &k) in self.joint_dofs.iter().enumerate() {
            out[BASE_PARAMS + i] = to[k] - from[k];
        }
        Ok(())
    }

    /// A workspace for [`ArticulatedBody::pose`].
    pub fn new_workspace(&self) -> BodyWorkspace {
        BodyWorkspace {
            state: self.model.new_state(),
            poses: self.shapes.new_poses(),
        }
    }

    /// Forward kinematics of configuration `q` and placement of the shapes.
    ///
    /// # Errors
    /// [`Error::Robot`] for a configuration of the wrong length or with non-finite
    /// values.
    pub fn pose(&self, q: &[f64], ws: &mut BodyWorkspace) -> Result<()> {
        self.model.forward(q, &mut ws.state)?;
        self.shapes.place(&ws.state, &mut ws.poses)?;
        Ok(())
    }

    /// The base's origin `c` (world frame) in the last [`ArticulatedBody::pose`].
    pub fn base_origin(&self, ws: &BodyWorkspace) -> Point3<f64> {
        ws.state
            .link_pose(self.base_link)
            .map_or_else(Point3::origin, |p| Point3::from(p.translation.vector))
    }

    /// The nonzero Jacobian columns of link `link`'s points at the last
    /// [`ArticulatedBody::pose`], as `(update parameter, column)` into `out` (cleared
    /// first): the three translations, the three base rotations about the base's
    /// origin, and the joints between the link and the base (eq. 2).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a link index beyond the model's.
    pub fn link_columns(
        &self,
        ws: &BodyWorkspace,
        link: usize,
        out: &mut Vec<(usize, Column)>,
    ) -> Result<()> {
        let chain = self.chains.get(link).ok_or(Error::OutOfRange {
            what: "link",
            index: link,
            len: self.chains.len(),
        })?;
        out.clear();
        let c = self.base_origin(ws);
        for k in 0..3 {
            out.push((k, Column::Constant(Vector3::ith(k, 1.0))));
        }
        for k in 0..3 {
            out.push((
                3 + k,
                Column::Rotation {
                    axis: Vector3::ith(k, 1.0),
                    origin: c,
                },
            ));
        }
        let joints = self.model.joints();
        for cj in chain {
            let (Some(frame), Some(joint)) = (ws.state.joint_frame(cj.joint), joints.get(cj.joint))
            else {
                continue;
            };
            let axis = frame.rotation * joint.axis.into_inner() * cj.gain;
            let column = match joint.kind {
                JointKind::Prismatic => Column::Constant(axis),
                _ => Column::Rotation {
                    axis,
                    origin: Point3::from(frame.translation.vector),
                },
            };
            match out.iter_mut().find(|(p, _)| *p == cj.param) {
                // A mimic joint and its source on one chain: their columns add, which
                // only works for two columns of the same kind about one axis; the
                // models here have no such chains, so keep the first.
                Some(_) => {}
                None => out.push((cj.param, column)),
            }
        }
        Ok(())
    }

    /// The Jacobian `∂m/∂δ` (eq. 1 with eq. 2) of the world point `p` moving with link
    /// `link` at the last [`ArticulatedBody::pose`], one column per update parameter,
    /// into `out` (length [`ArticulatedBody::dof`]; zero for parameters that do not
    /// move the link).
    ///
    /// # Errors
    /// [`Error::OutOfRange`] for a bad link, [`Error::DimensionMismatch`] for `out` of
    /// the wrong length.
    pub fn point_jacobian(
        &self,
        ws: &BodyWorkspace,
        link: usize,
        p: &Point3<f64>,
        scratch: &mut Vec<(usize, Column)>,
        out: &mut [Vector3<f64>],
    ) -> Result<()> {
        if out.len() != self.dof() {
            return Err(Error::DimensionMismatch {
                what: "point Jacobian columns",
                expected: self.dof(),
                got: out.len(),
            });
        }
        self.link_columns(ws, link, scratch)?;
        out.fill(Vector3::zeros());
        for (param, column) in scratch.iter() {
            if let Some(o) = out.get_mut(*param) {
                *o += column.at(p);
            }
        }
        Ok(())
    }

    /// Composes the update `delta` (length [`ArticulatedBody::dof`], parameters as in
    /// the module docs) into configuration `q`, whose pose `ws` holds (the last
    /// [`ArticulatedBody::pose`] of `q`): base `T(δt) · R_c(δω) · B`, joints `θ + δθ`
    /// clamped to their limits.
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for vectors of the wrong length,
    /// [`Error::NonFinite`] for a non-finite update.
    pub fn apply(&self, q: &mut [f64], delta: &[f64], ws: &BodyWorkspace) -> Result<()> {
        let n = self.dof();
        for (what, len) in [("configuration", q.len()), ("update", delta.len())] {
            if len != n {
                return Err(Error::DimensionMismatch {
                    what,
                    expected: n,
                    got: len,
                });
            }
        }
        if let Some((index, &value)) = delta.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "pose update",
                index,
                value,
            });
        }
        if delta[..BASE_PARAMS].iter().any(|&v| v != 0.0) {
            self.apply_base(q, delta, ws);
        }
        for (i, &k) in self.joint_dofs.iter().enumerate() {
            q[k] = (q[k] + delta[BASE_PARAMS + i]).clamp(self.lower[k], self.upper[k]);
        }
        Ok(())
    }

    /// The base part of [`ArticulatedBody::apply`] (a zero base update leaves the
    /// base's entries untouched, bit for bit).
    fn apply_base(&self, q: &mut [f64], delta: &[f64], ws: &BodyWorkspace) {
        let frame = ws
            .state
            .joint_frame(self.base_joint)
            .copied()
            .unwrap_or_else(Isometry3::identity);
        let base = ws
            .state
            .link_pose(self.base_link)
            .copied()
            .unwrap_or_else(Isometry3::identity);
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::new(delta[3], delta[4], delta[5]));
        let moved = Isometry3::from_parts(
            Translation3::from(
                base.translation.vector + Vector3::new(delta[0], delta[1], delta[2]),
            ),
            rotation * base.rotation,
        );
        let local = frame.inverse() * moved;
        let [tx, ty, tz, rz, ry, rx] = self.base_dofs;
        q[tx] = local.translation.x;
        q[ty] = local.translation.y;
        q[tz] = local.translation.z;
        let (roll, pitch, yaw) = local.rotation.to_rotation_matrix().euler_angles();
        let [yaw, pitch, roll] = nearest_euler([q[rz], q[ry], q[rx]], [yaw, pitch, roll]);
        q[rz] = yaw;
        q[ry] = pitch;
        q[rx] = roll;
    }
}

/// Of the two intrinsic z-y-x angle triples of one rotation, `(a, b, c)` and
/// `(a + π, π − b, c + π)`, each shifted by whole turns, the one nearest `previous`
/// (so that a tracked base's angles do not jump by 2π or flip branch).
fn nearest_euler(previous: [f64; 3], zyx: [f64; 3]) -> [f64; 3] {
    use std::f64::consts::{PI, TAU};
    let near = |angle: f64, reference: f64| {
        if reference.is_finite() {
            angle + TAU * ((reference - angle) / TAU).round()
        } else {
            angle
        }
    };
    let candidates = [zyx, [zyx[0] + PI, PI - zyx[1], zyx[2] + PI]];
    let mut best = zyx;
    let mut best_d = f64::INFINITY;
    for c in candidates {
        let shifted = [
            near(c[0], previous[0]),
            near(c[1], previous[1]),
            near(c[2], previous[2]),
        ];
        let d: f64 = shifted
            .iter()
            .zip(&previous)
            .map(|(a, b)| if b.is_finite() { (a - b).powi(2) } else { 0.0 })
            .sum();
        if d < best_d {
            best_d = d;
            best = shifted;
        }
    }
    best
}

/// The rotation of intrinsic z-y-x angles `(yaw, pitch, roll)` (`R_z R_y R_x`, the
/// URDF floating base's order).
pub fn rotation_zyx(yaw: f64, pitch: f64, roll: f64) -> Rotation3<f64> {
    Rotation3::from_euler_angles(roll, pitch, yaw)
}
