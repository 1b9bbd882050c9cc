//! Retargeting recorded motion clips ([`oac_core::motion_clip`]) onto a body model by
//! inverse kinematics.
//!
//! A DeepMimic clip drives pybullet's humanoid, whose proportions are not those of oac's
//! body models (shoulders 0.366 m apart instead of 0.453 m, upper arm 0.275 m instead
//! of 0.326 m, ...). [`Retargeter`] carries the motion over in four steps:
//!
//! 1. **Landmark ↔ point mapping.** Each clip [`Landmark`] is matched with the model's
//!    attached point of the same name (`marker_<name>` links, see `docs/models.md`):
//!    `r_shoulder`, `r_elbow`, `r_wrist`, `r_hip`, `r_knee`, `r_ankle` (and `l_`),
//!    `neck`, `head`, `pelvis`. A model without a `pelvis` point (the upper body) gets
//!    the origin of its floating base's link (`base_rx`'s child: `torso`, whose frame is
//!    the pelvis frame) instead. Landmarks without a counterpart (`chest` always; `neck`
//!    on the full body; the legs on the upper body) are not used, and model points
//!    without a landmark (`sternum`, `knuckles`, `palm`, fingertips) are not
//!    constrained: they follow their links.
//! 2. **Per-segment scaling.** The clip's rotations drive a [`Skeleton`] whose offsets
//!    are the model's own, measured at its neutral pose: pelvis → hip, hip → knee,
//!    knee → ankle, shoulder → elbow, elbow → wrist, neck → head, and the chest
//!    joint (which the models lack) on the pelvis → neck line at the humanoid's
//!    fraction 0.513 of that distance, with chest → shoulder and chest → neck to the
//!    model's shoulders and neck (the shoulders' midpoint when the model has no `neck`
//!    point). Every target segment therefore has the model's length and the clip's
//!    direction. This assumes that the model's neutral pose is the humanoid's rest pose
//!    (upright, arms hanging, facing +x, link frames parallel to the body frame), as
//!    it is for oac's body models (`docs/models.md`). The root translation is scaled by
//!    [`Retargeter::root_scale`]: the ratio of leg lengths (hip → knee → ankle, model /
//!    humanoid: 1.034 for the full body) when the model has legs, else of trunk
//!    heights (pelvis → neck: 1.096 for the upper body), or
//!    [`RetargetParams::root_scale`]. Offsets the model cannot give (the legs of the
//!    upper body) keep the humanoid's, multiplied by the root scale.
//! 3. **IK per frame.** All mapped points are solved at once: damped Gauss-Newton
//!    (Levenberg-Marquardt) on `Σ wᵢ |pᵢ(q) − tᵢ|² + ρ |q − q_prev|²` over the model's
//!    DOF, with the model's geometric Jacobians ([`Model::jacobian_into`]) of the
//!    [`IkTarget`] points and the same limit handling as [`crate::IkSolver`] (steps
//!    clamped into the limits, joints on a limit that the step pushes outward are
//!    locked for that step). Frame 0 starts at the neutral configuration with the base
//!    at the clip's root pose; every later frame is warm-started from the previous
//!    frame's solution, which `ρ` (`RetargetParams::smoothness`) also pulls towards:
//!    that fixes the directions the landmarks do not determine (the upper-arm twist with
//!    a straight elbow, the upper body's wrist joints, which no landmark constrains and
//!    which stay at 0). [`crate::IkSolver`] solves one target at a time; retargeting
//!    needs every landmark in one least-squares problem, hence this solver.
//! 4. **Restarts.** Joint limits can trap the warm start (an arm that must swing
//!    round a limit to follow the clip): when a limb's landmark stays more than
//!    [`RetargetParams::restart_threshold`] (1 cm) from its target, that limb's joints
//!    are redrawn within their limits [`RetargetParams::restarts`] times (4; seeded per
//!    frame and limb, so runs are identical) and the frame solved again; the best
//!    solution replaces the warm one if it lowers the cost by more than
//!    [`RetargetParams::restart_margin`]. On `dance_a` this takes the upper body's RMS
//!    residual from 5.0 to 3.2 cm. A limb is the set of DOF moving a maximal set of
//!    mapped points other than all of them (shoulder + elbow moving elbow and wrist).
//!    A restart may switch a shoulder to the other of its two parameterisations of
//!    the same arm direction (the three-axis chain reaches some directions both as
//!    flexion and as extension + abduction within the box limits), so the joint
//!    trajectory can jump where the landmarks do not.
//!
//! The floating base is solved with the limbs by default ([`BaseMode::Solve`]): the
//! models' trunks are rigid (no spine or neck joints) while the clip bends its chest
//! and neck, so the trunk is placed where it best fits the pelvis, shoulders, hips,
//! neck and head together, starting from the clip's root pose. [`BaseMode::FromRoot`]
//! instead sets the base to the clip's root pose each frame (position scaled) and holds
//! it. For the upper body the clip's legs are ignored (no leg points).
//!
//! The result ([`Retargeted`]) holds the joint trajectory (the model's DOF, at the
//! clip's frame times), the scaled targets and every landmark's residual per frame.
//! Residuals therefore measure what the model cannot follow — the clip's spine and neck
//! bending, joint-limit and joint-structure differences — not the proportions, which
//! step 2 removes. Everything is deterministic (seeded restarts, no threads).
//!
//! ```
//! use oac_core::MotionClip;
//! use robot_model::{Model, RetargetParams, Retargeter};
//!
//! let model = Model::from_urdf_file(concat!(
//!     env!("CARGO_MANIFEST_DIR"),
//!     "/../../datasets/models/human_upper_body.urdf"
//! ))?;
//! let clip = MotionClip::from_json_str(include_str!(
//!     "../../../datasets/motions/humanoid3d_punch.txt"
//! ))?
//! .resample(15.0)?;
//! let retargeter = Retargeter::new(&model, RetargetParams::default())?;
//! let out = retargeter.retarget(&clip)?;
//! assert_eq!(out.joints.dim(), model.dof());
//! assert_eq!(out.joints.len(), clip.len());
//! assert!(out.rms() < 0.03);
//! # Ok::<(), robot_model::Error>(())
//! ```

use crate::error::{Error, Result};
use crate::ik::IkTarget;
use crate::kinematics::{Frame, State};
use crate::model::Model;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix6xX, Point3, Vector3};
use oac_core::motion_clip::{Landmark, LimbOffsets, MotionClip, Skeleton};
use oac_core::{MarkerSet, Trajectory};

/// Names of the floating base's six DOF as the loader expands the URDF joint `base`.
const BASE_DOFS: [&str; 6] = [
    "base_tx", "base_ty", "base_tz", "base_rz", "base_ry", "base_rx",
];

/// How the floating base is set in each frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BaseMode {
    /// Solved with the limbs, so the rigid trunk fits the trunk landmarks (default).
    #[default]
    Solve,
    /// Set to the clip's root pose (position scaled) and held; only the limbs are solved.
    FromRoot,
}

/// Retargeting settings (checked by [`Retargeter::new`]).
#[derive(Debug, Clone, PartialEq)]
pub struct RetargetParams {
    /// How the floating base is set.
    pub base: BaseMode,
    /// Factor for the clip's root translation; `None`: the ratio of leg lengths, or of
    /// trunk heights for a model without legs (see the module docs).
    pub root_scale: Option<f64>,
    /// Weights of landmarks (default 1 for every mapped landmark; 0 drops one). Each
    /// landmark named must be mapped onto the model.
    pub weights: Vec<(Landmark, f64)>,
    /// `ρ`: weight of `|q − q_prev|²` against the squared residuals (m² per rad² or
    /// per m²); > 0.
    pub smoothness: f64,
    /// Iterations per frame.
    pub max_iterations: usize,
    /// A frame is done when no joint moves by more than this in an iteration (rad or m).
    pub step_tolerance: f64,
    /// Restarts per limb and frame when a limb's landmark is farther than
    /// `restart_threshold` from its target after the warm-started solve: the limb's
    /// joints are drawn uniformly within their limits (the rest kept) and solved again;
    /// the lowest cost wins if it is lower by more than `restart_margin`. 0 disables.
    pub restarts: usize,
    /// Residual (m) of a limb landmark above which its limb is restarted.
    pub restart_threshold: f64,
    /// Smallest decrease of the frame's cost (m²) for which a restart replaces the
    /// warm-started solution (keeps the trajectory from hopping between near-equal
    /// solutions).
    pub restart_margin: f64,
    /// Seed of the restarts (each frame and limb draws from its own stream).
    pub seed: u64,
}

impl Default for RetargetParams {
    fn default() -> Self {
        RetargetParams {
            base: BaseMode::Solve,
            root_scale: None,
            weights: Vec::new(),
            smoothness: 1e-4,
            max_iterations: 100,
            step_tolerance: 1e-7,
            restarts: 4,
            restart_threshold: 0.01,
            restart_margin: 2.5e-5,
            seed: 0,
        }
    }
}

/// A clip landmark and the model point it is matched with.
#[derive(Debug, Clone, PartialEq)]
pub struct LandmarkPoint {
    /// The clip landmark.
    pub landmark: Landmark,
    /// The model link carrying the point.
    pub link: usize,
    /// The point in the link frame (m).
    pub offset: Vector3<f64>,
    /// Weight in the IK.
    pub weight: f64,
}

/// The outcome of [`Retargeter::retarget`].
#[derive(Debug, Clone, PartialEq)]
pub struct Retargeted {
    /// Joint values per frame (the model's DOF in [`Model::dof_names`] order) at the
    /// clip's frame times.
    pub joints: Trajectory,
    /// The landmarks used, in the column order of `residuals`.
    pub landmarks: Vec<Landmark>,
    /// The scaled landmark targets (world frame, m; names [`Landmark::name`]).
    pub targets: MarkerSet,
    /// `residuals[frame][i]`: distance (m) of landmark `landmarks[i]`'s model point from
    /// its target.
    pub residuals: Vec<Vec<f64>>,
}

impl Retargeted {
    /// Root mean square of all residuals over all frames and landmarks (m).
    pub fn rms(&self) -> f64 {
        let (sum, n) = self
            .residuals
            .iter()
            .flatten()
            .fold((0.0, 0usize), |(s, n), r| (s + r * r, n + 1));
        if n == 0 {
            0.0
        } else {
            (sum / n as f64).sqrt()
        }
    }

    /// RMS residual of each frame over its landmarks (m).
    pub fn frame_rms(&self) -> Vec<f64> {
        self.residuals
            .iter()
            .map(|r| (r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt())
            .collect()
    }

    /// RMS residual of each landmark over the frames (m), in `landmarks` order.
    pub fn landmark_rms(&self) -> Vec<f64> {
        let frames = self.residuals.len().max(1) as f64;
        (0..self.landmarks.len())
            .map(|i| {
                let s: f64 = self
                    .residuals
                    .iter()
                    .map(|r| r.get(i).map_or(0.0, |x| x * x))
                    .sum();
                (s / frames).sqrt()
            })
            .collect()
    }

    /// Largest residual (m).
    pub fn max_residual(&self) -> f64 {
        self.residuals.iter().flatten().copied().fold(0.0, f64::max)
    }

    /// The configurations of every frame with the floating base moved by `place`
    /// (`world_from_clip_world`: the retargeted base pose `B` becomes `place · B`; e.g. a
    /// translation on the floor and a yaw turn the clip's performance about its frame-0
    /// floor point), then clamped to `model`'s limits. The base angles are the
    /// floating joint's ZYX Euler angles of the moved pose (no unwrapping).
    ///
    /// # Errors
    /// [`Error::UnknownJoint`] if `model` has no floating joint `base`;
    /// [`Error::JointVectorLength`] if `model` is not the model retargeted onto.
    pub fn placed(&self, model: &Model, place: &Isometry3<f64>) -> Result<Vec<Vec<f64>>> {
        if self.joints.dim() != model.dof() {
            return Err(Error::JointVectorLength {
                expected: model.dof(),
                got: self.joints.dim(),
            });
        }
        self.joints
            .samples()
            .map(|q| {
                let mut q = q.to_vec();
                place_configuration(model, &mut q, place)?;
                model.clamp(&mut q);
                Ok(q)
            })
            .collect()
    }
}

/// Moves the floating base of configuration `q` of `model` by `place`: the base pose
/// `B` (the floating joint `base`'s `tx, ty, tz` and ZYX Euler angles `rz, ry, rx`)
/// becomes `place · B`; the other joints are unchanged (no clamping, no unwrapping of
/// the angles).
///
/// # Errors
/// [`Error::UnknownJoint`] if `model` has no floating joint `base`;
/// [`Error::JointVectorLength`] for a `q` of the wrong length.
pub fn place_configuration(model: &Model, q: &mut [f64], place: &Isometry3<f64>) -> Result<()> {
    use nalgebra::{Translation3, UnitQuaternion};
    if q.len() != model.dof() {
        return Err(Error::JointVectorLength {
            expected: model.dof(),
            got: q.len(),
        });
    }
    let mut base = [0; 6];
    for (b, n) in base.iter_mut().zip(BASE_DOFS) {
        *b = model.dof_index(n)?;
    }
    let [tx, ty, tz, rz, ry, rx] = base;
    let pose = Isometry3::from_parts(
        Translation3::new(q[tx], q[ty], q[tz]),
        UnitQuaternion::from_euler_angles(q[rx], q[ry], q[rz]),
    );
    for (k, v) in base.iter().zip(base_values(&(place * pose), None)) {
        q[*k] = v;
    }
    Ok(())
}

/// Retargets clips onto one model (see the module docs).
#[derive(Debug, Clone)]
pub struct Retargeter<'m> {
    model: &'m Model,
    params: RetargetParams,
    points: Vec<LandmarkPoint>,
    skeleton: Skeleton,
    root_scale: f64,
    /// Configuration indices of `base_tx … base_rx`, if the model has them.
    base: Option<[usize; 6]>,
    /// The limbs that restarts redraw.
    limbs: Vec<Limb>,
}

/// A limb: the DOF that move a maximal set of mapped points short of all of them (an
/// arm: shoulder and elbow joints moving the elbow and wrist points), and those points.
#[derive(Debug, Clone, PartialEq)]
struct Limb {
    /// Configuration indices.
    dofs: Vec<usize>,
    /// Indices into [`Retargeter::points`].
    points: Vec<usize>,
}

/// The limbs of `model` for the mapped `points` (see [`Limb`]).
fn find_limbs(model: &Model, points: &[LandmarkPoint]) -> Vec<Limb> {
    let n = model.dof();
    // moved[k]: the points downstream of DOF k.
    let mut moved: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, p) in points.iter().enumerate() {
        let mut link = p.link;
        while let Some(j) = model.links().get(link).and_then(|l| l.parent_joint) {
            let Some(joint) = model.joints().get(j) else {
                break;
            };
            if let Some(k) = joint.dof {
                moved[k].push(i);
            }
            link = joint.parent;
        }
    }
    let all = points.len();
    let subset = |a: &[usize], b: &[usize]| a.iter().all(|x| b.contains(x));
    let mut limbs: Vec<Limb> = Vec::new();
    for k in 0..n {
        let set = &moved[k];
        if set.is_empty() || set.len() == all {
            continue;
        }
        let maximal = (0..n).all(|o| {
            let other = &moved[o];
            other.len() == all || !(subset(set, other) && other.len() > set.len())
        });
        if !maximal || limbs.iter().any(|l| l.points == *set) {
            continue;
        }
        let dofs = (0..n)
            .filter(|&o| !moved[o].is_empty() && subset(&moved[o], set))
            .collect();
        limbs.push(Limb {
            dofs,
            points: set.clone(),
        });
    }
    limbs
}

fn positive(name: &'static str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name,
            value,
            reason: "must be finite and positive",
        })
    }
}

impl<'m> Retargeter<'m> {
    /// A retargeter for `model` with checked settings: maps the landmarks onto the
    /// model's points and measures the model's skeleton at its neutral pose.
    pub fn new(model: &'m Model, params: RetargetParams) -> Result<Self> {
        positive("smoothness", params.smoothness)?;
        positive("step_tolerance", params.step_tolerance)?;
        if params.max_iterations == 0 {
            return Err(Error::InvalidParameter {
                name: "max_iterations",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if let Some(s) = params.root_scale {
            positive("root_scale", s)?;
        }
        positive("restart_threshold", params.restart_threshold)?;
        if !(params.restart_margin.is_finite() && params.restart_margin >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "restart_margin",
                value: params.restart_margin,
                reason: "must be finite and non-negative",
            });
        }
        let base = BASE_DOFS
            .iter()
            .map(|n| model.dof_index(n).ok())
            .collect::<Option<Vec<_>>>()
            .and_then(|v| <[usize; 6]>::try_from(v).ok());
        if base.is_none() && params.base == BaseMode::FromRoot {
            return Err(Error::UnknownJoint {
                name: "base_tx (BaseMode::FromRoot needs a floating joint `base`)".into(),
            });
        }
        let mut points = Vec::new();
        for landmark in Landmark::ALL {
            let found = match model.point_index(landmark.name()) {
                Ok(i) => model.points().get(i).map(|p| (p.link, p.offset)),
                Err(_) if landmark == Landmark::Pelvis => model
                    .joint_index("base_rx")
                    .ok()
                    .and_then(|j| model.joints().get(j))
                    .map(|j| (j.child, Vector3::zeros())),
                Err(_) => None,
            };
            if let Some((link, offset)) = found {
                points.push(LandmarkPoint {
                    landmark,
                    link,
                    offset,
                    weight: 1.0,
                });
            }
        }
        for &(landmark, w) in &params.weights {
            if !(w.is_finite() && w >= 0.0) {
                return Err(Error::InvalidParameter {
                    name: "weights",
                    value: w,
                    reason: "landmark weights must be finite and non-negative",
                });
            }
            let p = points
                .iter_mut()
                .find(|p| p.landmark == landmark)
                .ok_or_else(|| Error::UnknownPoint {
                    name: landmark.name().to_owned(),
                })?;
            p.weight = w;
        }
        if !points.iter().any(|p| p.weight > 0.0) {
            return Err(Error::Core(oac_core::Error::Empty {
                what: "clip landmarks mapped onto model points (with weight > 0)",
            }));
        }
        let (skeleton, leg_scale, trunk_scale) = measure_skeleton(model, &points)?;
        let root_scale = params
            .root_scale
            .unwrap_or(leg_scale.unwrap_or(trunk_scale));
        let skeleton = fill_missing(skeleton, root_scale);
        let limbs = find_limbs(model, &points);
        Ok(Retargeter {
            model,
            params,
            points,
            skeleton,
            root_scale,
            base,
            limbs,
        })
    }

    /// The settings.
    pub fn params(&self) -> &RetargetParams {
        &self.params
    }

    /// The landmarks used and their model points.
    pub fn points(&self) -> &[LandmarkPoint] {
        &self.points
    }

    /// The model's skeleton that the clip's rotations drive (oac body axes, m).
    pub fn skeleton(&self) -> &Skeleton {
        &self.skeleton
    }

    /// The factor applied to the clip's root translation.
    pub fn root_scale(&self) -> f64 {
        self.root_scale
    }

    /// The scaled landmark targets of frame `frame` (world frame, m), in
    /// [`Retargeter::points`] order.
    pub fn targets(&self, clip: &MotionClip, frame: usize) -> Result<Vec<Point3<f64>>> {
        let l = clip.landmarks_with(frame, &self.skeleton, self.root_scale)?;
        Ok(self.points.iter().map(|p| l.get(p.landmark)).collect())
    }

    /// The base values `[tx, ty, tz, rz, ry, rx]` for the root pose of frame `frame`,
    /// angles unwrapped to lie within π of `previous`.
    fn base_from_root(
        &self,
        clip: &MotionClip,
        frame: usize,
        previous: Option<[f64; 3]>,
    ) -> Result<[f64; 6]> {
        let pose = clip.world_from_root(frame, self.root_scale)?;
        Ok(base_values(&pose, previous))
    }

    /// Retargets every frame of `clip` (resample it first for another frame rate).
    pub fn retarget(&self, clip: &MotionClip) -> Result<Retargeted> {
        let model = self.model;
        let n = model.dof();
        let mut solver = FrameSolver::new(model);
        if self.params.base == BaseMode::FromRoot {
            if let Some(b) = self.base {
                for k in b {
                    solver.held[k] = true;
                }
            }
        }
        let names = self
            .points
            .iter()
            .map(|p| p.landmark.name().to_owned())
            .collect();
        let mut targets_set = MarkerSet::new(names)?;
        let mut q = model.neutral_configuration();
        let mut values = Vec::with_capacity(clip.len() * n);
        let mut residuals = Vec::with_capacity(clip.len());
        let mut targets: Vec<IkTarget> = Vec::with_capacity(self.points.len());
        for frame in 0..clip.len() {
            let positions = self.targets(clip, frame)?;
            targets.clear();
            targets.extend(
                self.points
                    .iter()
                    .zip(&positions)
                    .map(|(p, t)| IkTarget::position(p.link, p.offset, *t)),
            );
            if let Some(b) = self.base {
                if frame == 0 || self.params.base == BaseMode::FromRoot {
                    let prev = (frame > 0).then(|| [q[b[3]], q[b[4]], q[b[5]]]);
                    let v = self.base_from_root(clip, frame, prev)?;
                    for (k, x) in b.iter().zip(v) {
                        q[*k] = x;
                    }
                }
            }
            let reference = q.clone();
            let mut best = solver.solve(
                model,
                &self.points,
                &targets,
                &mut q,
                &reference,
                &self.params,
            )?;
            if self.params.restarts > 0 {
                solver.forward_residuals(model, &targets, &q)?;
                for (li, limb) in self.limbs.iter().enumerate() {
                    let worst = limb
                        .points
                        .iter()
                        .map(|&i| solver.residuals[i])
                        .fold(0.0, f64::max);
                    if worst <= self.params.restart_threshold {
                        continue;
                    }
                    let stream = (frame * self.limbs.len() + li) as u64;
                    let mut rng = oac_core::rng::item_rng(self.params.seed, stream);
                    let mut winner: Option<(f64, Vec<f64>)> = None;
                    for _ in 0..self.params.restarts {
                        let draw = model.random_configuration(&mut rng);
                        let mut start = q.clone();
                        for &k in &limb.dofs {
                            start[k] = draw[k];
                        }
                        let c = solver.solve(
                            model,
                            &self.points,
                            &targets,
                            &mut start,
                            &reference,
                            &self.params,
                        )?;
                        if winner.as_ref().is_none_or(|(w, _)| c < *w) {
                            winner = Some((c, start));
                        }
                    }
                    if let Some((c, start)) = winner {
                        if c < best - self.params.restart_margin {
                            best = c;
                            q.copy_from_slice(&start);
                        }
                    }
                }
            }
            solver.forward_residuals(model, &targets, &q)?;
            let r = solver.residuals.clone();
            residuals.push(r);
            let frame_targets: Vec<_> = positions.into_iter().map(Some).collect();
            let t = clip.times().get(frame).copied().unwrap_or(0.0);
            targets_set.push_frame(t, &frame_targets)?;
            values.extend_from_slice(&q);
        }
        let joints = Trajectory::new(clip.times().to_vec(), n, values)?;
        Ok(Retargeted {
            joints,
            landmarks: self.points.iter().map(|p| p.landmark).collect(),
            targets: targets_set,
            residuals,
        })
    }
}

/// `[tx, ty, tz, rz, ry, rx]` of a pose: the loader's floating base is translations,
/// then intrinsic z-y-x rotations, `R = Rz(rz) Ry(ry) Rx(rx)`; angles unwrapped to
/// within π of `previous` (`[rz, ry, rx]`).
pub(crate) fn base_values(pose: &Isometry3<f64>, previous: Option<[f64; 3]>) -> [f64; 6] {
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    let mut a = [yaw, pitch, roll];
    if let Some(p) = previous {
        let tau = std::f64::consts::TAU;
        for (x, p) in a.iter_mut().zip(p) {
            *x += tau * ((p - *x) / tau).round();
        }
    }
    let t = pose.translation.vector;
    [t.x, t.y, t.z, a[0], a[1], a[2]]
}

/// The model's skeleton from its neutral pose (`None` offsets where the model lacks
/// the points), the leg-length scale (if it has both legs) and the trunk scale.
fn measure_skeleton(
    model: &Model,
    points: &[LandmarkPoint],
) -> Result<(PartialSkeleton, Option<f64>, f64)> {
    let mut state = model.new_state();
    let mut q = model.neutral_configuration();
    // The base at the origin: the pelvis frame is the world frame.
    for n in BASE_DOFS {
        if let Ok(k) = model.dof_index(n) {
            q[k] = 0.0;
        }
    }
    model.forward(&q, &mut state)?;
    let at = |l: Landmark| {
        points
            .iter()
            .find(|p| p.landmark == l)
            .and_then(|p| state.point_on_link(p.link, &p.offset))
    };
    let human = Skeleton::humanoid();
    let pelvis = at(Landmark::Pelvis).unwrap_or_else(Point3::origin);
    let (rs, ls) = (at(Landmark::RightShoulder), at(Landmark::LeftShoulder));
    let neck = at(Landmark::Neck).or(match (rs, ls) {
        (Some(a), Some(b)) => Some(nalgebra::center(&a, &b)),
        _ => None,
    });
    // The chest joint on the pelvis → neck line at the humanoid's fraction.
    let h_chest = human.root_to_chest.norm();
    let h_trunk = (human.root_to_chest + human.chest_to_neck).norm();
    let chest = neck.map(|n| pelvis + (n - pelvis) * (h_chest / h_trunk));
    let diff = |a: Option<Point3<f64>>, b: Option<Point3<f64>>| match (a, b) {
        (Some(a), Some(b)) => Some(b - a),
        _ => None,
    };
    let side = |s: Landmark, e: Landmark, w: Landmark, h: Landmark, k: Landmark, a: Landmark| {
        let (s, e, w, h, k, a) = (at(s), at(e), at(w), at(h), at(k), at(a));
        PartialLimb {
            root_to_hip: diff(Some(pelvis), h),
            hip_to_knee: diff(h, k),
            knee_to_ankle: diff(k, a),
            chest_to_shoulder: diff(chest, s),
            shoulder_to_elbow: diff(s, e),
            elbow_to_wrist: diff(e, w),
        }
    };
    use Landmark::*;
    let sk = PartialSkeleton {
        root_to_chest: diff(Some(pelvis), chest),
        chest_to_neck: diff(chest, neck),
        neck_to_head: diff(neck, at(Head)),
        right: side(
            RightShoulder,
            RightElbow,
            RightWrist,
            RightHip,
            RightKnee,
            RightAnkle,
        ),
        left: side(
            LeftShoulder,
            LeftElbow,
            LeftWrist,
            LeftHip,
            LeftKnee,
            LeftAnkle,
        ),
    };
    let human_leg = human.right.hip_to_knee.norm() + human.right.knee_to_ankle.norm();
    let leg = |l: &PartialLimb| match (l.hip_to_knee, l.knee_to_ankle) {
        (Some(a), Some(b)) => Some(a.norm() + b.norm()),
        _ => None,
    };
    let leg_scale = match (leg(&sk.right), leg(&sk.left)) {
        (Some(a), Some(b)) => Some(0.5 * (a + b) / human_leg),
        _ => None,
    };
    let trunk_scale = neck.map_or(1.0, |n| (n - pelvis).norm() / h_trunk);
    for s in [leg_scale, Some(trunk_scale)].into_iter().flatten() {
        if !(s.is_finite() && s > 0.0) {
            return Err(Error::InvalidParameter {
                name: "root_scale (measured on the model)",
                value: s,
                reason: "the model's leg or trunk length must be positive",
            });
        }
    }
    Ok((sk, leg_scale, trunk_scale))
}

/// One side of a skeleton measured on a model (`None`: the model lacks a point).
struct PartialLimb {
    root_to_hip: Option<Vector3<f64>>,
    hip_to_knee: Option<Vector3<f64>>,
    knee_to_ankle: Option<Vector3<f64>>,
    chest_to_shoulder: Option<Vector3<f64>>,
    shoulder_to_elbow: Option<Vector3<f64>>,
    elbow_to_wrist: Option<Vector3<f64>>,
}

/// A skeleton measured on a model.
struct PartialSkeleton {
    root_to_chest: Option<Vector3<f64>>,
    chest_to_neck: Option<Vector3<f64>>,
    neck_to_head: Option<Vector3<f64>>,
    right: PartialLimb,
    left: PartialLimb,
}

/// The measured offsets, the humanoid's × `scale` where the model has none.
fn fill_missing(p: PartialSkeleton, scale: f64) -> Skeleton {
    let h = Skeleton::humanoid();
    let pick = |v: Option<Vector3<f64>>, d: Vector3<f64>| v.unwrap_or(d * scale);
    let limb = |m: PartialLimb, d: LimbOffsets| LimbOffsets {
        root_to_hip: pick(m.root_to_hip, d.root_to_hip),
        hip_to_knee: pick(m.hip_to_knee, d.hip_to_knee),
        knee_to_ankle: pick(m.knee_to_ankle, d.knee_to_ankle),
        chest_to_shoulder: pick(m.chest_to_shoulder, d.chest_to_shoulder),
        shoulder_to_elbow: pick(m.shoulder_to_elbow, d.shoulder_to_elbow),
        elbow_to_wrist: pick(m.elbow_to_wrist, d.elbow_to_wrist),
    };
    Skeleton {
        root_to_chest: pick(p.root_to_chest, h.root_to_chest),
        chest_to_neck: pick(p.chest_to_neck, h.chest_to_neck),
        neck_to_head: pick(p.neck_to_head, h.neck_to_head),
        right: limb(p.right, h.right),
        left: limb(p.left, h.left),
    }
}

/// Levenberg-Marquardt over all targets of a frame, with the limits handled as in
/// [`crate::IkSolver`]; buffers reused across frames.
struct FrameSolver {
    state: State,
    trial: State,
    jac: Matrix6xX<f64>,
    /// `Σ wᵢ Jᵢᵀ Jᵢ` (n × n).
    h: DMatrix<f64>,
    /// `Σ wᵢ Jᵢᵀ eᵢ − ρ (q − q_ref)`.
    g: DVector<f64>,
    dq: Vec<f64>,
    q_trial: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    /// DOF held fixed for the whole clip (the base in [`BaseMode::FromRoot`]).
    held: Vec<bool>,
    /// DOF locked in the current step (held, or on a limit the step pushes past).
    locked: Vec<bool>,
    /// Distance of each point from its target (m), by [`FrameSolver::forward_residuals`].
    residuals: Vec<f64>,
}

impl FrameSolver {
    fn new(model: &Model) -> Self {
        let n = model.dof();
        FrameSolver {
            state: model.new_state(),
            trial: model.new_state(),
            jac: model.new_jacobian(),
            h: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            dq: vec![0.0; n],
            q_trial: vec![0.0; n],
            lower: (0..n)
                .map(|k| model.dof_limits(k).map_or(f64::NEG_INFINITY, |l| l.lower))
                .collect(),
            upper: (0..n)
                .map(|k| model.dof_limits(k).map_or(f64::INFINITY, |l| l.upper))
                .collect(),
            held: vec![false; n],
            locked: vec![false; n],
            residuals: Vec::new(),
        }
    }

    /// FK of `q` into `state` and each target's residual into `residuals`.
    fn forward_residuals(&mut self, model: &Model, targets: &[IkTarget], q: &[f64]) -> Result<()> {
        model.forward(q, &mut self.state)?;
        self.residuals.clear();
        for t in targets {
            let x = self.state.link_poses()[t.link] * Point3::from(t.local_point);
            self.residuals.push((x - t.position).norm());
        }
        Ok(())
    }

    /// The cost of the configuration held in `state` (= `q`).
    fn cost(
        state: &State,
        points: &[LandmarkPoint],
        targets: &[IkTarget],
        q: &[f64],
        reference: &[f64],
        rho: f64,
    ) -> f64 {
        let fit: f64 = points
            .iter()
            .zip(targets)
            .map(|(p, t)| {
                let x = state.link_poses()[t.link] * Point3::from(t.local_point);
                p.weight * (x - t.position).norm_squared()
            })
            .sum();
        let reg: f64 = q
            .iter()
            .zip(reference)
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        fit + rho * reg
    }

    /// Minimises the frame's cost from `q` (clamped into the limits first); the result
    /// is left in `q`.
    fn solve(
        &mut self,
        model: &Model,
        points: &[LandmarkPoint],
        targets: &[IkTarget],
        q: &mut [f64],
        reference: &[f64],
        params: &RetargetParams,
    ) -> Result<f64> {
        let n = q.len();
        let rho = params.smoothness;
        model.clamp(q);
        model.forward(q, &mut self.state)?;
        let mut cost = Self::cost(&self.state, points, targets, q, reference, rho);
        let mut lambda = 1e-3;
        for _ in 0..params.max_iterations {
            // Normal equations of the linearised problem.
            self.h.fill(0.0);
            for k in 0..n {
                self.g[k] = -rho * (q[k] - reference[k]);
            }
            for (p, t) in points.iter().zip(targets) {
                if p.weight == 0.0 {
                    continue;
                }
                model.jacobian_into(
                    &self.state,
                    t.link,
                    &t.local_point,
                    Frame::World,
                    &mut self.jac,
                )?;
                let x = self.state.link_poses()[t.link] * Point3::from(t.local_point);
                let e = t.position - x;
                for a in 0..n {
                    let ja = Vector3::new(self.jac[(0, a)], self.jac[(1, a)], self.jac[(2, a)]);
                    if ja == Vector3::zeros() {
                        continue;
                    }
                    self.g[a] += p.weight * ja.dot(&e);
                    for b in a..n {
                        let jb = Vector3::new(self.jac[(0, b)], self.jac[(1, b)], self.jac[(2, b)]);
                        let v = p.weight * ja.dot(&jb);
                        self.h[(a, b)] += v;
                        if b != a {
                            self.h[(b, a)] += v;
                        }
                    }
                }
            }
            // Damped steps until the cost decreases.
            let mut accepted = false;
            let mut step = 0.0f64;
            while lambda <= 1e8 {
                if !self.limited_step(q, rho + lambda) {
                    lambda *= 10.0;
                    continue;
                }
                for ((t, x), d) in self.q_trial.iter_mut().zip(q.iter()).zip(&self.dq) {
                    *t = x + d;
                }
                model.clamp(&mut self.q_trial);
                model.forward(&self.q_trial, &mut self.trial)?;
                let c = Self::cost(&self.trial, points, targets, &self.q_trial, reference, rho);
                if c < cost {
                    step = q
                        .iter()
                        .zip(&self.q_trial)
                        .map(|(a, b)| (a - b).abs())
                        .fold(0.0, f64::max);
                    q.copy_from_slice(&self.q_trial);
                    std::mem::swap(&mut self.state, &mut self.trial);
                    cost = c;
                    lambda = (lambda * 0.3).max(1e-9);
                    accepted = true;
                    break;
                }
                lambda *= 10.0;
            }
            if !accepted || step < params.step_tolerance {
                break;
            }
        }
        Ok(cost)
    }

    /// The step `dq` solving `(H + μ I) dq = g` over the free joints, with joints that
    /// are held, or on a limit and pushed past it, locked (an active-set clamp, as in
    /// [`crate::IkSolver`]). Returns `false` if the system could not be factored.
    fn limited_step(&mut self, q: &[f64], mu: f64) -> bool {
        let n = q.len();
        self.locked.copy_from_slice(&self.held);
        loop {
            let free: Vec<usize> = (0..n).filter(|&k| !self.locked[k]).collect();
            let m = free.len();
            self.dq.fill(0.0);
            if m == 0 {
                return true;
            }
            let a = DMatrix::from_fn(m, m, |r, c| {
                self.h[(free[r], free[c])] + if r == c { mu } else { 0.0 }
            });
            let b = DVector::from_fn(m, |r, _| self.g[free[r]]);
            let Some(chol) = a.cholesky() else {
                return false;
            };
            let x = chol.solve(&b);
            for (r, &k) in free.iter().enumerate() {
                self.dq[k] = x[r];
            }
            let mut newly = false;
            for &k in &free {
                let at_lower = q[k] <= self.lower[k] && self.dq[k] < 0.0;
                let at_upper = q[k] >= self.upper[k] && self.dq[k] > 0.0;
                if at_lower || at_upper {
                    self.locked[k] = true;
                    newly = true;
                }
            }
            if !newly {
                return true;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// The base values reproduce the pose through the loader's floating joint.
    #[test]
    fn base_values_match_the_floating_joint() {
        let model = Model::from_urdf_file(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../datasets/models/human_full_body.urdf"
        ))
        .unwrap();
        let pose = Isometry3::from_parts(
            nalgebra::Translation3::new(0.3, -0.2, 0.9),
            UnitQuaternion::from_euler_angles(0.2, -0.3, 2.5),
        );
        let v = base_values(&pose, None);
        let mut q = model.neutral_configuration();
        for (n, x) in BASE_DOFS.iter().zip(v) {
            q[model.dof_index(n).unwrap()] = x;
        }
        let mut s = model.new_state();
        model.forward(&q, &mut s).unwrap();
        let pelvis = model.link_index("pelvis").unwrap();
        let got = s.link_poses()[pelvis];
        assert!((got.translation.vector - pose.translation.vector).norm() < 1e-12);
        assert!(got.rotation.angle_to(&pose.rotation) < 1e-12);
        // Unwrapping keeps the angles near the previous ones.
        let w = base_values(&pose, Some([2.5 + 6.0, 0.0, 0.0]));
        assert!((w[3] - (2.5 + std::f64::consts::TAU)).abs() < 1e-12);
    }
}
