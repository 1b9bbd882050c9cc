//! Synthetic stereo hand sequences after Romero et al. (2008), Fig. 6: a hand waving,
//! pushing a box, moving a cup and rotating it, seen by a humanoid stereo head, with
//! noisy contours and noise-free ground truth. `docs/romero2008-hand-sequences.md`
//! gives every parameter and why it is plausible.
//!
//! # Scene
//!
//! World frame (`CONVENTIONS.md`): origin on the table top, directly below the midpoint
//! of the two camera centres; x forward (away from the head, towards the demonstrator
//! across the table), y left, z up; metres. The table top is the plane z = 0; it is not
//! rendered (it is background, as after skin-colour segmentation).
//!
//! The head ([`stereo_head`]): two 640 × 480 cameras, f = 520 px, 9 cm apart along y,
//! [`GeneratorParams::eye_height_m`] = 0.30 m above the table, both verging on a
//! fixation point 0.5 m away and 20° below the horizontal.
//!
//! The hand is `datasets/models/human_hand.urdf` (embedded), plus, when
//! [`GeneratorParams::forearm`] is set (default), a forearm stub: a fixed link
//! [`FOREARM_LINK`] of two side-by-side capsules (5.8 × 3.6 cm section) from the wrist,
//! covered from [`FOREARM_CUFF_M`] on by a sleeve (a cylinder [`SceneObject`], so not
//! skin). The hand silhouette therefore ends at a cuff line across the forearm a few
//! centimetres proximal to the wrist, as in skin-colour tracking with long sleeves.
//! Contour points on the stub carry the forearm link; fingertip ground truth never
//! uses it.
//!
//! # Sequences
//!
//! [`SequenceKind`] lists them; the docs page has every number. About 4 s each at
//! 25 Hz by default. Waving is periodic in time (about 1 Hz); the manipulation
//! sequences are laid out in phases of the sequence (so they fit any frame count):
//! approach with the digits closing (first 20–28 %), manipulation (to 85–88 %), then
//! hold (or, pushing, let go). Motions follow minimum-jerk profiles.
//!
//! Grasps are closed by contact with the object, not scripted: from a seeded
//! pre-shape, each digit's joints close in turn, proximal first, in 0.01 rad steps
//! with the joints after them straight, each until a link it moves would enter the
//! object's signed-distance surface (capsules sampled along their axis); a joint whose
//! links start inside extends until they are free. So each phalanx comes to rest on
//! the cup and the fingers wrap it whatever the seeded placement. Objects follow the
//! hand rigidly once gripped. Hand–object penetration during the approach is not
//! checked.
//!
//! # Noise and ground truth
//!
//! Each frame is rendered in both views ([`Renderer::render_stereo`]); the outer hand
//! contour is extracted ([`ContourTracer::hand_contour`]), and then every contour point
//! gets independent Gaussian jitter of σ = [`GeneratorParams::contour_noise_px`] in x
//! and y. The ground-truth world points and links per point, the fingertip positions
//! and the joint values are noise-free.
//!
//! # Randomness
//!
//! Everything depends on the seed passed to [`Generator::sequence`] only: the
//! sequence's design (amplitudes, phases, placements, pre-shapes) from one stream,
//! each frame's contour noise from its own ([`oac_core::rng::item_rng`]), and the
//! renderer is bit-identical for any thread count, so a sequence is the same for any
//! number of rayon threads.

use crate::error::{Error, Result};
use crate::render::{
    Contour2d, ContourTracer, ObjectShape, Renderer, Scene, SceneObject, ViewBuffers, LABEL_HAND,
};
use nalgebra::{
    Isometry3, Matrix3, Point3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3,
};
use oac_core::rng::{item_rng, item_seed};
use oac_core::{Camera, Intrinsics, StereoRig};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;
use robot_model::{BodyShapes, Model, Primitive, ShapePoses, State};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The hand model, embedded so that nothing is read at run time.
const HAND_URDF: &str = include_str!("../../../datasets/models/human_hand.urdf");

/// Name of the forearm stub link added to the hand model ([`GeneratorParams::forearm`]).
pub const FOREARM_LINK: &str = "forearm";
/// Distance (m) from the wrist joint centre, along the forearm, to the sleeve's cuff:
/// the visible skin of the forearm stub ends there.
pub const FOREARM_CUFF_M: f64 = 0.06;
/// Radius (m) of each of the two forearm capsules.
const FOREARM_CAPSULE_RADIUS_M: f64 = 0.018;
/// Half the distance (m) between the two forearm capsule axes (across the wrist, along
/// the hand's y): section 2 × (0.011 + 0.018) = 5.8 cm wide, 3.6 cm thick.
const FOREARM_CAPSULE_OFFSET_M: f64 = 0.011;
/// Forearm capsule cap centres, distal and proximal (m along the forearm from the
/// wrist centre): the distal caps overlap the palm box (which starts 1 cm proximal of
/// the wrist centre), the proximal ones lie inside the sleeve.
const FOREARM_CAPS_M: (f64, f64) = (0.012, 0.14);
/// Sleeve: a cylinder of this radius (m) and length (m) from the cuff on.
const SLEEVE_RADIUS_M: f64 = 0.042;
const SLEEVE_LENGTH_M: f64 = 0.12;

/// Fingertip links, thumb first.
const TIP_LINKS: [&str; 5] = [
    "tip_thumb",
    "tip_index",
    "tip_middle",
    "tip_ring",
    "tip_little",
];

/// The 20 joints of the digits, in the order of [`Digits`]: the thumb's four, then for
/// each finger abduction, MCP flexion, PIP, DIP.
const DIGIT_JOINTS: [&str; 20] = [
    "thumb_cmc_flex",
    "thumb_cmc_abd",
    "thumb_mcp",
    "thumb_ip",
    "index_mcp_abd",
    "index_mcp_flex",
    "index_pip",
    "index_dip",
    "middle_mcp_abd",
    "middle_mcp_flex",
    "middle_pip",
    "middle_dip",
    "ring_mcp_abd",
    "ring_mcp_flex",
    "ring_pip",
    "ring_dip",
    "little_mcp_abd",
    "little_mcp_flex",
    "little_pip",
    "little_dip",
];

/// The links of each digit's chain, proximal first.
const DIGIT_LINKS: [[&str; 3]; 5] = [
    ["thumb_metacarpal", "thumb_proximal", "thumb_distal"],
    ["index_proximal", "index_middle", "index_distal"],
    ["middle_proximal", "middle_middle", "middle_distal"],
    ["ring_proximal", "ring_middle", "ring_distal"],
    ["little_proximal", "little_middle", "little_distal"],
];

/// The joints that close a grasp, per digit, proximal first: (index into [`Digits`],
/// index into the digit's [`DIGIT_LINKS`] of the link the joint places). For the
/// thumb, the CMC flexion keeps its pre-shape (it sets how far the thumb turns across
/// the palm) and the CMC's palmar abduction brings the metacarpal to the object.
const CLOSING: [&[(usize, usize)]; 5] = [
    &[(1, 0), (2, 1), (3, 2)],
    &[(5, 0), (6, 1), (7, 2)],
    &[(9, 0), (10, 1), (11, 2)],
    &[(13, 0), (14, 1), (15, 2)],
    &[(17, 0), (18, 1), (19, 2)],
];

/// Floating-base joints of the hand model, in the order of its configuration vector.
const BASE_JOINTS: [&str; 6] = [
    "base_tx", "base_ty", "base_tz", "base_rz", "base_ry", "base_rx",
];

/// Joint values of the digits (order of [`DIGIT_JOINTS`]), rad.
type Digits = [f64; 20];

/// Auto-grasp: flexion step (rad) and the most steps per joint.
const GRASP_STEP_RAD: f64 = 0.01;
const GRASP_MAX_STEPS: usize = 250;
/// Points sampled along a capsule's axis for the contact test.
const CAPSULE_SAMPLES: usize = 7;

/// The four sequences of Romero et al. (2008), Fig. 6.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum SequenceKind {
    /// An open flat hand, palm facing the cameras about 0.5 m away, swinging side to
    /// side about an axis near the wrist (±20–25°, about 1 Hz); no object. The paper's
    /// planar case: "the hand contour points lie in the same plane, facing the
    /// cameras and without any object".
    Waving,
    /// The hand, fingers partly flexed, behind a 8–10 cm box on the table, pushing it
    /// 5–8 cm towards the robot and sideways; the box hides the fingertips in some
    /// frames.
    Pushing,
    /// A cup-like cylinder (r = 4 cm, h = 10 cm) grasped from the side, the fingers
    /// wrapped round it, lifted and carried 10–20 cm sideways.
    Moving,
    /// The same cylinder grasped from above, fingers spread round its rim, and turned
    /// 60–90° about the vertical.
    Rotating,
}

impl SequenceKind {
    /// All four, in the paper's order of Figs. 7–10.
    pub const ALL: [SequenceKind; 4] = [
        SequenceKind::Waving,
        SequenceKind::Pushing,
        SequenceKind::Moving,
        SequenceKind::Rotating,
    ];

    /// Lower-case name: "waving", "pushing", "moving", "rotating".
    pub fn name(self) -> &'static str {
        match self {
            SequenceKind::Waving => "waving",
            SequenceKind::Pushing => "pushing",
            SequenceKind::Moving => "moving",
            SequenceKind::Rotating => "rotating",
        }
    }

    /// Position in [`SequenceKind::ALL`].
    fn index(self) -> usize {
        match self {
            SequenceKind::Waving => 0,
            SequenceKind::Pushing => 1,
            SequenceKind::Moving => 2,
            SequenceKind::Rotating => 3,
        }
    }

    /// Wrist extension and radial deviation (rad) of the forearm stub: the direction
    /// of the forearm relative to the hand.
    fn wrist_rad(self) -> (f64, f64) {
        match self {
            SequenceKind::Waving => (0.0, 0.0),
            SequenceKind::Pushing => (35f64.to_radians(), 0.0),
            SequenceKind::Moving => (10f64.to_radians(), 0.0),
            SequenceKind::Rotating => (25f64.to_radians(), 0.0),
        }
    }
}

/// Settings of the generator. [`Default`] gives the documented values (see
/// `docs/romero2008-hand-sequences.md`); [`GeneratorParams::check`] validates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GeneratorParams {
    /// Frames per sequence. Default 100 (4 s at 25 Hz). The manipulation motions are
    /// laid out over the whole sequence, whatever its length.
    pub frames: usize,
    /// Frame rate (Hz). Default 25 (video rate, as the stereo heads of the time).
    pub rate_hz: f64,
    /// σ (pixels) of the Gaussian jitter added to each coordinate of every contour
    /// point after extraction. Default 0.5 px (the boundary error of a skin-colour
    /// silhouette at this resolution; see the docs page).
    pub contour_noise_px: f64,
    /// Image width (pixels). Default 640.
    pub image_width: u32,
    /// Image height (pixels). Default 480.
    pub image_height: u32,
    /// Focal length (pixels, both axes; square pixels, no distortion). Default 520
    /// (a 4 mm lens on a 1/3" sensor at 640 × 480: 63.2° × 49.6° field of view).
    pub focal_px: f64,
    /// Distance between the two camera centres (m). Default 0.09.
    pub baseline_m: f64,
    /// Height of the camera centres above the table top (m). Default 0.30.
    pub eye_height_m: f64,
    /// Distance (m) from the midpoint of the camera centres to the fixation point on
    /// which both optical axes verge. Default 0.5.
    pub fixation_distance_m: f64,
    /// Angle (rad) of the fixation point below the horizontal (the head's tilt).
    /// Default 20°.
    pub gaze_depression_rad: f64,
    /// Render the forearm stub and its sleeve (module docs). Default true.
    pub forearm: bool,
}

impl Default for GeneratorParams {
    fn default() -> Self {
        Self {
            frames: 100,
            rate_hz: 25.0,
            contour_noise_px: 0.5,
            image_width: 640,
            image_height: 480,
            focal_px: 520.0,
            baseline_m: 0.09,
            eye_height_m: 0.30,
            fixation_distance_m: 0.5,
            gaze_depression_rad: 20f64.to_radians(),
            forearm: true,
        }
    }
}

impl GeneratorParams {
    /// Checks every setting: at least 2 frames; a positive finite rate; a finite
    /// non-negative noise below 10 px; an image of 32 to 8192 pixels a side; a focal
    /// length in (0, 10⁵) px; a baseline in (0, 1] m; an eye height in [0.15, 2] m
    /// (above the 10 cm objects); a fixation distance in [0.2, 3] m; a depression in
    /// [0°, 80°].
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first offending setting.
    pub fn check(&self) -> Result<()> {
        let bad = |name: &'static str, value: f64, reason: &'static str| {
            Err(Error::InvalidParameter {
                name,
                value,
                reason,
            })
        };
        if self.frames < 2 {
            return bad("frames", self.frames as f64, "at least 2 frames");
        }
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0) {
            return bad("rate_hz", self.rate_hz, "must be finite and positive (Hz)");
        }
        if !(self.contour_noise_px >= 0.0 && self.contour_noise_px < 10.0) {
            return bad(
                "contour_noise_px",
                self.contour_noise_px,
                "must lie in [0, 10) px",
            );
        }
        for (name, v) in [
            ("image_width", self.image_width),
            ("image_height", self.image_height),
        ] {
            if !(32..=8192).contains(&v) {
                return bad(name, f64::from(v), "must lie in [32, 8192] pixels");
            }
        }
        if !(self.focal_px > 0.0 && self.focal_px < 1e5) {
            return bad("focal_px", self.focal_px, "must lie in (0, 1e5) px");
        }
        if !(self.baseline_m > 0.0 && self.baseline_m <= 1.0) {
            return bad("baseline_m", self.baseline_m, "must lie in (0, 1] m");
        }
        if !(self.eye_height_m >= 0.15 && self.eye_height_m <= 2.0) {
            return bad("eye_height_m", self.eye_height_m, "must lie in [0.15, 2] m");
        }
        if !(self.fixation_distance_m >= 0.2 && self.fixation_distance_m <= 3.0) {
            return bad(
                "fixation_distance_m",
                self.fixation_distance_m,
                "must lie in [0.2, 3] m",
            );
        }
        if !(self.gaze_depression_rad >= 0.0 && self.gaze_depression_rad <= 80f64.to_radians()) {
            return bad(
                "gaze_depression_rad",
                self.gaze_depression_rad,
                "must lie in [0, 80] degrees (as rad)",
            );
        }
        Ok(())
    }

    /// Duration (s) of a sequence: `(frames − 1) / rate_hz`, first to last frame.
    pub fn duration_s(&self) -> f64 {
        (self.frames.saturating_sub(1)) as f64 / self.rate_hz
    }

    /// The midpoint of the camera centres (world, m).
    fn head_centre(&self) -> Point3<f64> {
        Point3::new(0.0, 0.0, self.eye_height_m)
    }

    /// The fixation point (world, m).
    fn fixation_point(&self) -> Point3<f64> {
        let d = self.gaze_depression_rad;
        self.head_centre() + self.fixation_distance_m * Vector3::new(d.cos(), 0.0, -d.sin())
    }
}

/// The humanoid stereo head of `params` (module docs): left camera at
/// `y = +baseline/2`, right at `−baseline/2`, both at `eye_height_m` above the table,
/// each optical axis through the fixation point (symmetric vergence), image rows
/// parallel to the horizontal. Principal point at the image centre
/// (`((w − 1)/2, (h − 1)/2)`), square pixels, no distortion.
///
/// # Errors
/// [`Error::InvalidParameter`] for bad `params` ([`GeneratorParams::check`]).
pub fn stereo_head(params: &GeneratorParams) -> Result<StereoRig> {
    params.check()?;
    let k = Intrinsics::new(
        params.focal_px,
        params.focal_px,
        0.5 * (f64::from(params.image_width) - 1.0),
        0.5 * (f64::from(params.image_height) - 1.0),
    )?;
    let fixation = params.fixation_point();
    let camera = |y: f64| -> Result<Camera> {
        let centre = params.head_centre() + Vector3::new(0.0, y, 0.0);
        let z = (fixation - centre).normalize();
        // Rows horizontal: camera x (right) is horizontal, y (down) completes the frame.
        let x = z.cross(&Vector3::z()).normalize();
        let y_axis = z.cross(&x);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y_axis, z]));
        Ok(Camera::new(
            k,
            params.image_width,
            params.image_height,
            Isometry3::from_parts(
                Translation3::from(centre.coords),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
        )?)
    };
    Ok(StereoRig::new(
        camera(0.5 * params.baseline_m)?,
        camera(-0.5 * params.baseline_m)?,
    )?)
}

/// One stereo frame of a [`Sequence`].
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Frame number in the sequence (time `index / rate_hz`); frames whose view had no
    /// hand pixels are left out, so indices may skip.
    pub index: usize,
    /// Time (s) from the first frame.
    pub time_s: f64,
    /// The left view's outer hand contour: noisy points (ideal pixels = observed, the
    /// head has no distortion), with the noise-free ground-truth world point and hand
    /// link of each point (before noise, from the renderer).
    pub left: Contour2d,
    /// The right view's contour, as `left`.
    pub right: Contour2d,
    /// Hand pixels (after occlusion by objects) in the left and right view.
    pub hand_pixels: [usize; 2],
    /// World positions (m) of the fingertip links `tip_thumb`, `tip_index`,
    /// `tip_middle`, `tip_ring`, `tip_little` (forward kinematics; the fingertip
    /// surface on each distal phalanx's axis).
    pub tips_world: [Point3<f64>; 5],
    /// The rigid objects of the scene at this frame, in render order: the sleeve
    /// first when [`GeneratorParams::forearm`] is set, then the manipulated object (if
    /// any). With [`Generator::model`] and `hand_state_q` they reproduce the frame's
    /// scene exactly (e.g. to render the hand without its occluders).
    pub objects: Vec<SceneObject>,
    /// The hand's configuration: the 26 values of `human_hand.urdf`'s degrees of
    /// freedom, in the model's order (`base_tx, _ty, _tz, _rz, _ry, _rx`, then the
    /// digits); see [`Generator::model`].
    pub hand_state_q: Vec<f64>,
}

/// A generated sequence.
#[derive(Debug, Clone, PartialEq)]
pub struct Sequence {
    /// Which sequence.
    pub kind: SequenceKind,
    /// The stereo head that saw it ([`stereo_head`]).
    pub rig: StereoRig,
    /// The frames, in time order.
    pub frames: Vec<Frame>,
    /// Frames left out because a view had no hand pixels (none with the defaults).
    pub skipped: usize,
}

/// The sequence generator: the stereo head, the hand scenes (one per kind: they
/// differ in the forearm's angle), and per rayon worker a renderer with its buffers,
/// reused across frames and sequences.
///
/// Frames are independent (each has its own noise stream), so a sequence is cut into
/// as many contiguous runs of frames as the current rayon pool has threads, rendered
/// in parallel (each render is itself row-parallel); the output does not depend on the
/// cut.
#[derive(Debug, Clone)]
pub struct Generator {
    params: GeneratorParams,
    rig: StereoRig,
    scenes: Vec<Scene>,
    index: HandIndex,
    workers: Vec<Worker>,
    /// Scratch of the grasp planner.
    state: State,
    poses: ShapePoses,
}

/// One rayon worker's copy of the scene, its render buffers and contour tracer.
#[derive(Debug, Clone)]
struct Worker {
    scene: Scene,
    renderer: Renderer,
    left: ViewBuffers,
    right: ViewBuffers,
    tracer: ContourTracer,
    state: State,
}

/// What every frame of one sequence shares.
struct FrameContext<'a> {
    motion: &'a Motion,
    index: &'a HandIndex,
    rig: &'a StereoRig,
    rate_hz: f64,
    frames: usize,
    noise: Option<Normal<f64>>,
    seq_seed: u64,
    /// Scene object index of the sleeve and of the manipulated object.
    sleeve: Option<usize>,
    object: Option<usize>,
    forearm_link: Option<usize>,
    sleeve_from_forearm: Isometry3<f64>,
}

impl Generator {
    /// A generator for `params`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad `params`; [`Error::Robot`] if the embedded
    /// hand model does not load (it does).
    pub fn new(params: GeneratorParams) -> Result<Self> {
        let rig = stereo_head(&params)?;
        let scenes = SequenceKind::ALL
            .iter()
            .map(|&k| Ok(Scene::new(hand_model(params.forearm, k.wrist_rad())?)?))
            .collect::<Result<Vec<_>>>()?;
        let first = scenes.first().ok_or(Error::Empty {
            what: "generator scenes",
        })?;
        let index = HandIndex::new(first.model(), first.shapes())?;
        let state = first.new_state();
        let poses = first.shapes().new_poses();
        Ok(Self {
            params,
            rig,
            scenes,
            index,
            workers: Vec::new(),
            state,
            poses,
        })
    }

    /// The settings.
    pub fn params(&self) -> &GeneratorParams {
        &self.params
    }

    /// The stereo head ([`stereo_head`]).
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The hand model used for `kind`: `human_hand.urdf`, with the forearm stub link
    /// [`FOREARM_LINK`] appended as the last link when [`GeneratorParams::forearm`] is
    /// set (the other link indices, the degrees of freedom and their order are those
    /// of `human_hand.urdf`). [`Contour2d::link`] indexes its links.
    pub fn model(&self, kind: SequenceKind) -> &Model {
        // One scene per kind was built in `new`.
        self.scenes[kind.index()].model()
    }

    /// Generates sequence `kind` from `seed` (module docs).
    ///
    /// # Errors
    /// Only on internal inconsistencies (a non-finite pose); never for a validated
    /// generator and any seed.
    pub fn sequence(&mut self, kind: SequenceKind, seed: u64) -> Result<Sequence> {
        let seq_seed = item_seed(seed, kind.index() as u64);
        let mut rng = item_rng(seq_seed, 0);
        let mut scene = self.scenes[kind.index()].clone();
        let motion = Motion::draw(
            kind,
            &self.params,
            &mut rng,
            &scene,
            &self.index,
            &mut self.state,
            &mut self.poses,
        )?;
        scene.clear_objects();
        let sleeve = if self.params.forearm {
            Some(scene.add_object(SceneObject::new(
                ObjectShape::Cylinder {
                    radius: SLEEVE_RADIUS_M,
                    length: SLEEVE_LENGTH_M,
                },
                Isometry3::identity(),
            )?))
        } else {
            None
        };
        let object = match motion.object_shape() {
            Some(shape) => Some(scene.add_object(SceneObject::new(shape, Isometry3::identity())?)),
            None => None,
        };
        let noise = if self.params.contour_noise_px > 0.0 {
            Some(Normal::new(0.0, self.params.contour_noise_px).map_err(|_| {
                Error::InvalidParameter {
                    name: "contour_noise_px",
                    value: self.params.contour_noise_px,
                    reason: "must be a valid standard deviation",
                }
            })?)
        } else {
            None
        };
        let n = self.params.frames;
        let ctx = FrameContext {
            motion: &motion,
            index: &self.index,
            rig: &self.rig,
            rate_hz: self.params.rate_hz,
            frames: n,
            noise,
            seq_seed,
            sleeve,
            object,
            forearm_link: scene.model().link_index(FOREARM_LINK).ok(),
            sleeve_from_forearm: Isometry3::from_parts(
                Translation3::new(-(FOREARM_CUFF_M + 0.5 * SLEEVE_LENGTH_M), 0.0, 0.0),
                UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
            ),
        };
        let runs = rayon::current_num_threads().clamp(1, n);
        while self.workers.len() < runs {
            self.workers.push(Worker {
                renderer: Renderer::new(&scene),
                state: scene.new_state(),
                scene: scene.clone(),
                left: ViewBuffers::new(),
                right: ViewBuffers::new(),
                tracer: ContourTracer::new(),
            });
        }
        let workers = self.workers.get_mut(..runs).ok_or(Error::Empty {
            what: "generator workers",
        })?;
        let results: Vec<Result<Vec<Option<Frame>>>> = workers
            .par_iter_mut()
            .enumerate()
            .map(|(r, worker)| {
                worker.scene.clone_from(&scene);
                (r * n / runs..(r + 1) * n / runs)
                    .map(|i| worker.frame(i, &ctx))
                    .collect()
            })
            .collect();
        let mut frames = Vec::with_capacity(n);
        let mut skipped = 0;
        for run in results {
            for frame in run? {
                match frame {
                    Some(f) => frames.push(f),
                    None => skipped += 1,
                }
            }
        }
        Ok(Sequence {
            kind,
            rig: self.rig.clone(),
            frames,
            skipped,
        })
    }
}

impl Worker {
    /// Frame `i` of the sequence of `ctx`; `None` when a view has no hand pixels.
    fn frame(&mut self, i: usize, ctx: &FrameContext<'_>) -> Result<Option<Frame>> {
        let u = i as f64 / (ctx.frames.max(2) - 1) as f64;
        let t = i as f64 / ctx.rate_hz;
        let pose = ctx.motion.at(u, t);
        let model = self.scene.model();
        let mut q = model.neutral_configuration();
        ctx.index.write(&pose.world_from_hand, &pose.digits, &mut q);
        model.clamp(&mut q);
        model.forward(&q, &mut self.state)?;
        if let (Some(s), Some(l)) = (ctx.sleeve, ctx.forearm_link) {
            let world_from_forearm = *self.state.link_pose(l).ok_or(Error::Empty {
                what: "forearm link pose",
            })?;
            if let Some(o) = self.scene.objects_mut().get_mut(s) {
                o.set_world_from_object(world_from_forearm * ctx.sleeve_from_forearm)?;
            }
        }
        if let (Some(k), Some(p)) = (ctx.object, pose.object) {
            if let Some(o) = self.scene.objects_mut().get_mut(k) {
                o.set_world_from_object(p)?;
            }
        }
        self.renderer.render_stereo(
            &self.scene,
            &self.state,
            ctx.rig,
            &mut self.left,
            &mut self.right,
        )?;
        let contours = (
            self.tracer.hand_contour(&self.left),
            self.tracer.hand_contour(&self.right),
        );
        let (mut left, mut right) = match contours {
            (Ok(l), Ok(r)) => (l, r),
            (Err(Error::Empty { .. }), _) | (_, Err(Error::Empty { .. })) => return Ok(None),
            (Err(e), _) | (_, Err(e)) => return Err(e),
        };
        if let Some(noise) = &ctx.noise {
            let mut rng = item_rng(ctx.seq_seed, 1 + i as u64);
            for p in left.points.iter_mut().chain(right.points.iter_mut()) {
                p.x += noise.sample(&mut rng);
                p.y += noise.sample(&mut rng);
            }
        }
        let mut tips_world = [Point3::origin(); 5];
        for (tip, &link) in tips_world.iter_mut().zip(&ctx.index.tips) {
            let pose = self.state.link_pose(link).ok_or(Error::Empty {
                what: "fingertip link pose",
            })?;
            *tip = Point3::from(pose.translation.vector);
        }
        Ok(Some(Frame {
            index: i,
            time_s: t,
            left,
            right,
            hand_pixels: [self.left.count(LABEL_HAND), self.right.count(LABEL_HAND)],
            tips_world,
            objects: self.scene.objects().to_vec(),
            hand_state_q: q,
        }))
    }
}

/// `human_hand.urdf`, with the forearm stub (module docs) at wrist extension and
/// radial deviation `wrist_rad` when `forearm` is set.
fn hand_model(forearm: bool, wrist_rad: (f64, f64)) -> Result<Model> {
    if !forearm {
        return Ok(Model::from_urdf_str(HAND_URDF)?);
    }
    let (r, dy) = (FOREARM_CAPSULE_RADIUS_M, FOREARM_CAPSULE_OFFSET_M);
    let (a, b) = FOREARM_CAPS_M;
    let centre = -0.5 * (a + b);
    let length = b - a;
    let capsule = |y: f64| {
        format!(
            r#"<collision><origin xyz="{centre} {y} 0" rpy="0 1.5707963267948966 0"/><geometry><capsule radius="{r}" length="{length}"/></geometry></collision>"#
        )
    };
    // The forearm frame: x distal along the forearm, origin at the wrist centre. Wrist
    // extension e turns the forearm towards the back of the hand (rotation about the
    // hand's y by +e maps -x to (-cos e, 0, sin e)); radial deviation about z.
    let (e, dev) = wrist_rad;
    let snippet = format!(
        r#"
  <link name="{FOREARM_LINK}">{c1}{c2}</link>
  <joint name="{FOREARM_LINK}_joint" type="fixed">
    <parent link="palm"/>
    <child link="{FOREARM_LINK}"/>
    <origin xyz="0 0 0" rpy="0 {e} {dev}"/>
  </joint>
</robot>"#,
        c1 = capsule(dy),
        c2 = capsule(-dy),
    );
    let end = HAND_URDF.rfind("</robot>").ok_or(Error::Empty {
        what: "hand URDF </robot> tag",
    })?;
    let mut urdf = String::with_capacity(HAND_URDF.len() + snippet.len());
    urdf.push_str(HAND_URDF.get(..end).unwrap_or(HAND_URDF));
    urdf.push_str(&snippet);
    Ok(Model::from_urdf_str(&urdf)?)
}

/// Configuration indices of the hand model and the shapes of each digit.
#[derive(Debug, Clone)]
struct HandIndex {
    /// Configuration indices of [`BASE_JOINTS`].
    base: [usize; 6],
    /// Configuration indices of [`DIGIT_JOINTS`].
    digits: [usize; 20],
    /// Link indices of [`TIP_LINKS`].
    tips: [usize; 5],
    /// Shape indices of each link of each digit's chain ([`DIGIT_LINKS`]).
    chain_shapes: [[Vec<usize>; 3]; 5],
}

impl HandIndex {
    fn new(model: &Model, shapes: &BodyShapes) -> Result<Self> {
        let mut base = [0; 6];
        for (b, name) in base.iter_mut().zip(BASE_JOINTS) {
            *b = model.dof_index(name)?;
        }
        let mut digits = [0; 20];
        for (d, name) in digits.iter_mut().zip(DIGIT_JOINTS) {
            *d = model.dof_index(name)?;
        }
        let mut tips = [0; 5];
        for (t, name) in tips.iter_mut().zip(TIP_LINKS) {
            *t = model.link_index(name)?;
        }
        let mut chain_shapes: [[Vec<usize>; 3]; 5] = Default::default();
        for (chain, links) in chain_shapes.iter_mut().zip(DIGIT_LINKS) {
            for (slot, name) in chain.iter_mut().zip(links) {
                let link = model.link_index(name)?;
                *slot = shapes
                    .shapes()
                    .iter()
                    .enumerate()
                    .filter(|(_, s)| s.link() == link)
                    .map(|(i, _)| i)
                    .collect();
            }
        }
        Ok(Self {
            base,
            digits,
            tips,
            chain_shapes,
        })
    }

    /// Writes the hand pose (as the floating base: translation, then z-y-x Euler
    /// angles, `R = Rz Ry Rx`) and the digits into configuration `q`.
    fn write(&self, world_from_hand: &Isometry3<f64>, digits: &Digits, q: &mut [f64]) {
        let t = world_from_hand.translation.vector;
        let (roll, pitch, yaw) = world_from_hand.rotation.euler_angles();
        for (&k, v) in self.base.iter().zip([t.x, t.y, t.z, yaw, pitch, roll]) {
            if let Some(slot) = q.get_mut(k) {
                *slot = v;
            }
        }
        for (&k, &v) in self.digits.iter().zip(digits) {
            if let Some(slot) = q.get_mut(k) {
                *slot = v;
            }
        }
    }
}

/// The state of the scene at one instant.
struct Pose {
    world_from_hand: Isometry3<f64>,
    digits: Digits,
    object: Option<Isometry3<f64>>,
}

/// Minimum-jerk profile `10s³ − 15s⁴ + 6s⁵` of `s` clamped to `[0, 1]` (Flash &
/// Hogan 1985): zero velocity and acceleration at both ends.
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

/// Progress `(u − a) / (b − a)` of `u` through the phase `[a, b]`, clamped to `[0, 1]`.
fn phase(u: f64, a: f64, b: f64) -> f64 {
    ((u - a) / (b - a)).clamp(0.0, 1.0)
}

fn lerp_digits(a: &Digits, b: &Digits, s: f64) -> Digits {
    let mut out = *a;
    for (o, (&x, &y)) in out.iter_mut().zip(a.iter().zip(b)) {
        *o = x + s * (y - x);
    }
    out
}

/// A rotation whose columns are the hand frame's axes in the world: fingers `x`, the
/// back of the hand `z` (the two are orthonormalised, `x` kept), `y = z × x`.
fn hand_rotation(x: Vector3<f64>, z: Vector3<f64>) -> UnitQuaternion<f64> {
    let x = x.normalize();
    let z = (z - x * x.dot(&z)).normalize();
    let y = z.cross(&x);
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(
        &[x, y, z],
    )))
}

/// The finger pre-shape of a grasp before the fingers close on the object: per finger
/// (index, middle, ring, little) MCP abduction `spread ± spread_jitter`, MCP and PIP
/// flexion uniform in their ranges, DIP flexion in 0–0.1 rad; thumb CMC flexion and
/// abduction in theirs, thumb MCP and IP straight (rad). The joint layout of the
/// 20-vector is `close_grasp`'s.
struct PreShape {
    spread: [f64; 4],
    spread_jitter: f64,
    mcp: (f64, f64),
    pip: (f64, f64),
    thumb_flex: (f64, f64),
    thumb_abd: (f64, f64),
}

impl PreShape {
    /// The joint values, drawn finger by finger, then the thumb.
    fn draw(&self, rng: &mut impl Rng) -> [f64; 20] {
        let mut pre = [0.0; 20];
        for (f, s) in self.spread.iter().enumerate() {
            let b = 4 * (f + 1);
            pre[b] = s + uniform(rng, -self.spread_jitter, self.spread_jitter);
            pre[b + 1] = uniform(rng, self.mcp.0, self.mcp.1);
            pre[b + 2] = uniform(rng, self.pip.0, self.pip.1);
            pre[b + 3] = uniform(rng, 0.0, 0.1);
        }
        pre[0] = uniform(rng, self.thumb_flex.0, self.thumb_flex.1);
        pre[1] = uniform(rng, self.thumb_abd.0, self.thumb_abd.1);
        pre
    }
}

/// Uniform draw from `[a, b]`.
fn uniform(rng: &mut impl Rng, a: f64, b: f64) -> f64 {
    a + (b - a) * rng.random::<f64>()
}

/// `+1` or `-1` with equal probability.
fn sign(rng: &mut impl Rng) -> f64 {
    if rng.random::<bool>() {
        1.0
    } else {
        -1.0
    }
}

/// A rigid object for the contact test of the auto-grasp.
#[derive(Debug, Clone, Copy)]
struct Obstacle {
    shape: ObjectShape,
    object_from_world: Isometry3<f64>,
}

impl Obstacle {
    /// Signed distance (m) of world point `p` to the object: negative inside.
    fn distance(&self, p: &Point3<f64>) -> f64 {
        let l = self.object_from_world * p;
        match self.shape {
            ObjectShape::Box { size } => {
                let q = l.coords.abs() - 0.5 * size;
                q.map(|v| v.max(0.0)).norm() + q.max().min(0.0)
            }
            ObjectShape::Cylinder { radius, length } => {
                let dr = l.x.hypot(l.y) - radius;
                let dz = l.z.abs() - 0.5 * length;
                dr.max(0.0).hypot(dz.max(0.0)) + dr.max(dz).min(0.0)
            }
            ObjectShape::Capsule { radius, length } => {
                let z = l.z.clamp(-0.5 * length, 0.5 * length);
                (l.coords - Vector3::new(0.0, 0.0, z)).norm() - radius
            }
            ObjectShape::Sphere { radius } => l.coords.norm() - radius,
        }
    }
}

/// Whether a shape of links `from..` of digit `digit`'s chain penetrates `obstacle`,
/// for the shape poses in `poses`.
fn links_hit(
    index: &HandIndex,
    shapes: &BodyShapes,
    poses: &ShapePoses,
    digit: usize,
    from: usize,
    obstacle: &Obstacle,
) -> bool {
    let Some(chain) = index.chain_shapes.get(digit) else {
        return false;
    };
    chain.iter().skip(from).flatten().any(|&s| {
        let (Some(shape), Some(pose)) = (shapes.shapes().get(s), poses.world_from_local().get(s))
        else {
            return false;
        };
        match *shape.primitive() {
            Primitive::Capsule {
                half_height,
                radius,
            } => (0..CAPSULE_SAMPLES).any(|k| {
                let y = half_height * (2.0 * k as f64 / (CAPSULE_SAMPLES - 1) as f64 - 1.0);
                obstacle.distance(&(pose * Point3::new(0.0, y, 0.0))) < radius
            }),
            ref other => {
                obstacle.distance(&Point3::from(pose.translation.vector)) < other.bounding_radius()
            }
        }
    })
}

/// Closes the digits from `pre` with the hand at `world_from_hand` onto `obstacle`
/// (module docs). Per digit, proximal joint first, each closing joint ([`CLOSING`])
/// moves with the closing joints after it straight (0, or their lower limit if that
/// is above 0): it flexes in [`GRASP_STEP_RAD`] steps until the next step would push a
/// link it moves into the object (or would pass its upper limit); if a link it moves
/// is inside already, it extends until they are free (or it reaches its lower limit).
/// The next joint then does the same from there. So each phalanx in turn comes to
/// rest on the object and the finger wraps round it, and a stage never leaves a link
/// inside the object that its start left free.
fn close_grasp(
    scene: &Scene,
    index: &HandIndex,
    world_from_hand: &Isometry3<f64>,
    pre: &Digits,
    obstacle: &Obstacle,
    state: &mut State,
    poses: &mut ShapePoses,
) -> Result<Digits> {
    let model = scene.model();
    let mut digits = *pre;
    let mut q = model.neutral_configuration();
    let limits = |j: usize| {
        index
            .digits
            .get(j)
            .and_then(|&dof| model.dof_limits(dof))
            .map_or((-PI, PI), |l| (l.lower, l.upper))
    };
    let mut hits = |digits: &Digits, d: usize, link: usize| -> Result<bool> {
        index.write(world_from_hand, digits, &mut q);
        model.forward(&q, state)?;
        scene.shapes().place(state, poses)?;
        Ok(links_hit(index, scene.shapes(), poses, d, link, obstacle))
    };
    for (d, closing) in CLOSING.iter().enumerate() {
        for (k, &(j, link)) in closing.iter().enumerate() {
            for &(later, _) in closing.iter().skip(k + 1) {
                digits[later] = limits(later).0.max(0.0);
            }
            let (lower, upper) = limits(j);
            if hits(&digits, d, link)? {
                // Extend until free.
                for _ in 0..GRASP_MAX_STEPS {
                    let next = digits[j] - GRASP_STEP_RAD;
                    if next < lower {
                        break;
                    }
                    digits[j] = next;
                    if !hits(&digits, d, link)? {
                        break;
                    }
                }
            } else {
                // Flex until the next step would touch.
                for _ in 0..GRASP_MAX_STEPS {
                    let old = digits[j];
                    let next = old + GRASP_STEP_RAD;
                    if next > upper {
                        break;
                    }
                    digits[j] = next;
                    if hits(&digits, d, link)? {
                        digits[j] = old;
                        break;
                    }
                }
            }
        }
    }
    Ok(digits)
}

/// The motion of one sequence, drawn from its seed (one value per sequence, so the
/// variants' sizes do not matter).
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
enum Motion {
    Waving(Waving),
    Manipulation(Manipulation),
}

/// Waving: the open hand swings about its palm normal through a pivot near the wrist.
#[derive(Debug, Clone)]
struct Waving {
    /// The hand at zero swing.
    world_from_hand: Isometry3<f64>,
    /// Pivot (world) and swing axis (the palm normal).
    pivot: Point3<f64>,
    axis: Unit<Vector3<f64>>,
    amplitude_rad: f64,
    frequency_hz: f64,
    phase_rad: f64,
    /// Sideways (image-horizontal) sway: direction, amplitude (m), phase; at half the
    /// swing frequency.
    sway_dir: Vector3<f64>,
    sway_m: f64,
    sway_phase_rad: f64,
    /// Depth bob towards the cameras at the swing frequency.
    bob_dir: Vector3<f64>,
    bob_m: f64,
    bob_phase_rad: f64,
    digits: Digits,
}

/// What the hand does to the object after gripping it.
#[derive(Debug, Clone, Copy)]
enum Manip {
    /// Translate by `displacement` with a minimum-jerk profile, lifting by
    /// `lift_m · sin(π s)` on the way.
    Carry {
        displacement: Vector3<f64>,
        lift_m: f64,
    },
    /// Turn by `angle_rad` about the vertical through `axis_point`.
    Turn {
        axis_point: Point3<f64>,
        angle_rad: f64,
    },
}

/// Pushing, moving, rotating: approach and grip, manipulate, hold or release.
#[derive(Debug, Clone)]
struct Manipulation {
    shape: ObjectShape,
    object_start: Isometry3<f64>,
    /// The hand at the grip, object at its start.
    grip_hand: Isometry3<f64>,
    /// Where the hand starts, relative to the grip (world, m).
    approach_offset: Vector3<f64>,
    /// Where the hand goes after the manipulation, relative to its end (world, m).
    release_offset: Vector3<f64>,
    pre: Digits,
    grip: Digits,
    manip: Manip,
    /// Phase boundaries (fractions of the sequence): hand arrives, digits closed,
    /// manipulation ends.
    arrive: f64,
    closed: f64,
    manip_end: f64,
}

impl Motion {
    #[allow(clippy::too_many_arguments)]
    fn draw(
        kind: SequenceKind,
        params: &GeneratorParams,
        rng: &mut impl Rng,
        scene: &Scene,
        index: &HandIndex,
        state: &mut State,
        poses: &mut ShapePoses,
    ) -> Result<Motion> {
        Ok(match kind {
            SequenceKind::Waving => Motion::Waving(Waving::draw(params, rng)),
            SequenceKind::Pushing => {
                Motion::Manipulation(Manipulation::pushing(params, rng, scene, index, state)?)
            }
            SequenceKind::Moving => Motion::Manipulation(Manipulation::moving(
                params, rng, scene, index, state, poses,
            )?),
            SequenceKind::Rotating => Motion::Manipulation(Manipulation::rotating(
                params, rng, scene, index, state, poses,
            )?),
        })
    }

    fn object_shape(&self) -> Option<ObjectShape> {
        match self {
            Motion::Waving(_) => None,
            Motion::Manipulation(m) => Some(m.shape),
        }
    }

    /// The scene at sequence fraction `u ∈ [0, 1]`, time `t_s`.
    fn at(&self, u: f64, t_s: f64) -> Pose {
        match self {
            Motion::Waving(w) => w.at(t_s),
            Motion::Manipulation(m) => m.at(u),
        }
    }
}

impl Waving {
    fn draw(params: &GeneratorParams, rng: &mut impl Rng) -> Waving {
        let eye = params.head_centre();
        // The centre of the hand (9 cm distal of the wrist: the palm's distal end)
        // near the fixation point, a little higher.
        let centre = params.fixation_point()
            + Vector3::new(
                uniform(rng, -0.03, 0.03),
                uniform(rng, -0.03, 0.03),
                uniform(rng, 0.04, 0.07),
            );
        let to_eye = (eye - centre).normalize();
        // Palm towards the head (back of the hand away), fingers up in the image.
        let up = (Vector3::z() - to_eye * to_eye.z).normalize();
        let r0 = hand_rotation(up, -to_eye);
        // Small static tilts about the hand's x (fingers) and y axes.
        let tilt = UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(r0 * Vector3::x()),
            uniform(rng, -6f64, 6.0).to_radians(),
        ) * UnitQuaternion::from_axis_angle(
            &Unit::new_normalize(r0 * Vector3::y()),
            uniform(rng, -6f64, 6.0).to_radians(),
        );
        let r = tilt * r0;
        let x = r * Vector3::x();
        let wrist = centre - 0.09 * x;
        let world_from_hand = Isometry3::from_parts(Translation3::from(wrist.coords), r);
        let pivot = wrist - 0.05 * x;
        let axis = Unit::new_normalize(r * Vector3::z());
        // Open, flat hand: fingers spread a little, slight relaxed flexion.
        let mut digits = [0.0; 20];
        let spread = [0.10, 0.0, -0.10, -0.20];
        for (f, s) in spread.iter().enumerate() {
            let b = 4 * (f + 1);
            digits[b] = s + uniform(rng, -0.03, 0.03);
            digits[b + 1] = uniform(rng, 0.0, 0.06);
            digits[b + 2] = uniform(rng, 0.0, 0.06);
            digits[b + 3] = uniform(rng, 0.0, 0.04);
        }
        // The thumb extended in the palm plane, 45–50° radial of the fingers (CMC
        // abduction in this model is palmar, so it stays near its lower limit).
        digits[0] = uniform(rng, -0.26, -0.18);
        digits[1] = uniform(rng, -0.17, -0.08);
        digits[2] = uniform(rng, 0.0, 0.08);
        digits[3] = uniform(rng, 0.0, 0.10);
        Waving {
            world_from_hand,
            pivot,
            axis,
            amplitude_rad: uniform(rng, 20.0, 25.0).to_radians(),
            frequency_hz: uniform(rng, 0.9, 1.1),
            phase_rad: uniform(rng, 0.0, TAU),
            sway_dir: r * Vector3::y(),
            sway_m: uniform(rng, 0.01, 0.02),
            sway_phase_rad: uniform(rng, 0.0, TAU),
            bob_dir: to_eye,
            bob_m: uniform(rng, 0.005, 0.01),
            bob_phase_rad: uniform(rng, 0.0, TAU),
            digits,
        }
    }

    fn at(&self, t_s: f64) -> Pose {
        let w = TAU * self.frequency_hz * t_s;
        let angle = self.amplitude_rad * (w + self.phase_rad).sin();
        let swing = UnitQuaternion::from_axis_angle(&self.axis, angle);
        let about_pivot =
            Translation3::from(self.pivot.coords) * swing * Translation3::from(-self.pivot.coords);
        let shift = self.sway_dir * (self.sway_m * (0.5 * w + self.sway_phase_rad).sin())
            + self.bob_dir * (self.bob_m * (w + self.bob_phase_rad).sin());
        Pose {
            world_from_hand: Translation3::from(shift) * about_pivot * self.world_from_hand,
            digits: self.digits,
            object: None,
        }
    }
}

impl Manipulation {
    fn at(&self, u: f64) -> Pose {
        let arrive = min_jerk(phase(u, 0.0, self.arrive));
        let close = min_jerk(phase(u, 0.5 * self.arrive, self.closed));
        let m = min_jerk(phase(u, self.closed, self.manip_end));
        let release = min_jerk(phase(u, self.manip_end, 1.0));
        let moved: Isometry3<f64> = match self.manip {
            Manip::Carry {
                displacement,
                lift_m,
            } => Isometry3::from_parts(
                Translation3::from(displacement * m + Vector3::z() * (lift_m * (PI * m).sin())),
                UnitQuaternion::identity(),
            ),
            Manip::Turn {
                axis_point,
                angle_rad,
            } => {
                Translation3::from(axis_point.coords)
                    * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle_rad * m)
                    * Translation3::from(-axis_point.coords)
            }
        };
        let offset = self.approach_offset * (1.0 - arrive) + self.release_offset * release;
        Pose {
            world_from_hand: Translation3::from(offset) * moved * self.grip_hand,
            digits: lerp_digits(&self.pre, &self.grip, close),
            object: Some(moved * self.object_start),
        }
    }

    /// Pushing (module docs and the docs page).
    fn pushing(
        params: &GeneratorParams,
        rng: &mut impl Rng,
        scene: &Scene,
        index: &HandIndex,
        state: &mut State,
    ) -> Result<Manipulation> {
        let side = uniform(rng, 0.08, 0.10);
        let work = params.fixation_point();
        let centre = Point3::new(
            work.x + uniform(rng, -0.02, 0.02),
            uniform(rng, -0.04, 0.04),
            0.5 * side,
        );
        // Push direction: towards the robot and sideways by 15–35°.
        let psi = sign(rng) * uniform(rng, 15.0, 35.0).to_radians();
        let d = Vector3::new(-psi.cos(), psi.sin(), 0.0);
        // The box yawed so that its x faces are normal to the push (x = -d).
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), -psi);
        let object_start = Isometry3::from_parts(Translation3::from(centre.coords), yaw);
        // The hand: palm facing the push direction, fingers down, tilted 10° so the
        // fingertips lead.
        let g = uniform(rng, 5.0, 15.0).to_radians();
        let x = -g.cos() * Vector3::z() + g.sin() * d;
        let palmar = g.cos() * d + g.sin() * Vector3::z();
        let r = hand_rotation(x, -palmar);
        let mut digits = [0.0; 20];
        let spread = [0.05, 0.0, -0.05, -0.10];
        for (f, s) in spread.iter().enumerate() {
            let b = 4 * (f + 1);
            digits[b] = s + uniform(rng, -0.03, 0.03);
            digits[b + 1] = uniform(rng, 0.25, 0.45);
            digits[b + 2] = uniform(rng, 0.45, 0.65);
            digits[b + 3] = uniform(rng, 0.2, 0.4);
        }
        digits[0] = uniform(rng, 0.25, 0.45);
        digits[1] = uniform(rng, 0.1, 0.3);
        digits[2] = uniform(rng, 0.2, 0.4);
        digits[3] = uniform(rng, 0.15, 0.35);
        // Contact: the index, middle and ring tips at the box's rear face, the leading
        // one 3 mm behind it, their mean on the face's vertical centre line,
        // 3.5–5 cm above the table.
        let hand_only = Isometry3::from_parts(Translation3::identity(), r);
        let mut q = scene.model().neutral_configuration();
        index.write(&hand_only, &digits, &mut q);
        scene.model().clamp(&mut q);
        scene.model().forward(&q, state)?;
        let mut mean = Vector3::zeros();
        let mut lead = f64::NEG_INFINITY;
        for &l in index.tips.get(1..4).unwrap_or(&[]) {
            if let Some(p) = state.link_pose(l) {
                mean += p.translation.vector / 3.0;
                lead = lead.max(d.dot(&p.translation.vector));
            }
        }
        let contact = centre - d * (0.5 * side + 0.003)
            + Vector3::z() * (uniform(rng, 0.035, 0.05) - 0.5 * side);
        let wrist = contact.coords - mean - d * (lead - d.dot(&mean));
        let grip_hand = Isometry3::from_parts(Translation3::from(wrist), r);
        let dist = uniform(rng, 0.05, 0.08);
        Ok(Manipulation {
            shape: ObjectShape::Box {
                size: Vector3::repeat(side),
            },
            object_start,
            grip_hand,
            approach_offset: -d * uniform(rng, 0.06, 0.10) + Vector3::z() * 0.02,
            release_offset: -d * 0.03 + Vector3::z() * 0.01,
            pre: digits,
            grip: digits,
            manip: Manip::Carry {
                displacement: d * dist,
                lift_m: 0.0,
            },
            arrive: 0.2,
            closed: 0.2,
            manip_end: 0.85,
        })
    }

    /// Moving (module docs and the docs page).
    fn moving(
        params: &GeneratorParams,
        rng: &mut impl Rng,
        scene: &Scene,
        index: &HandIndex,
        state: &mut State,
        poses: &mut ShapePoses,
    ) -> Result<Manipulation> {
        let (radius, height) = (0.04, 0.10);
        let work = params.fixation_point();
        let dir = sign(rng);
        let centre = Point3::new(
            work.x + uniform(rng, -0.02, 0.03),
            dir * uniform(rng, 0.05, 0.08),
            0.5 * height,
        );
        let object_start = Isometry3::from_parts(
            Translation3::from(centre.coords),
            UnitQuaternion::identity(),
        );
        // The hand at the cup's +y side, 60–85° round from the far side (azimuth alpha
        // from +x: the demonstrator's front-right), palm towards the axis, fingers
        // horizontal towards the robot, thumb up; a small roll in the palm plane
        // (fingers a little down).
        let alpha = uniform(rng, 60.0, 85.0).to_radians();
        let x0 = Vector3::new(-alpha.sin(), alpha.cos(), 0.0);
        let z = Vector3::new(alpha.cos(), alpha.sin(), 0.0);
        let roll = uniform(rng, 8.0, 15.0).to_radians();
        let x = x0 * roll.cos() - Vector3::z() * roll.sin();
        let r = hand_rotation(x, z);
        // The cup axis 6–7 cm distal of the wrist (under the finger bases), the palm
        // surface (z = -12.5 mm) 13–16 mm from the cup, so that the model's thenar (the
        // thumb metacarpal capsule, 1 cm proud of the palm box) clears it; the hand's
        // mid-plane y = 0 at 5–5.5 cm above the table.
        let axis_in_hand = Vector3::new(
            uniform(rng, 0.06, 0.07),
            0.0,
            -(radius + 0.0125 + uniform(rng, 0.013, 0.016)),
        );
        let grasp_z = uniform(rng, 0.05, 0.055);
        let grip_hand = Isometry3::from_parts(
            Translation3::from(Vector3::new(centre.x, centre.y, grasp_z) - r * axis_in_hand),
            r,
        );
        let pre = PreShape {
            spread: [0.05, 0.0, -0.05, -0.10],
            spread_jitter: 0.03,
            mcp: (0.0, 0.15),
            pip: (0.0, 0.15),
            thumb_flex: (0.0, 0.15),
            thumb_abd: (0.2, 0.4),
        }
        .draw(rng);
        let obstacle = Obstacle {
            shape: ObjectShape::Cylinder {
                radius,
                length: height,
            },
            object_from_world: object_start.inverse(),
        };
        let grip = close_grasp(scene, index, &grip_hand, &pre, &obstacle, state, poses)?;
        // Carry sideways (along -dir y, ±25°), 10–20 cm, lifting 3–5 cm.
        let heading = -dir * FRAC_PI_2 + uniform(rng, -25.0, 25.0).to_radians();
        let dist = uniform(rng, 0.10, 0.20);
        Ok(Manipulation {
            shape: obstacle.shape,
            object_start,
            grip_hand,
            approach_offset: z * uniform(rng, 0.05, 0.08) + Vector3::z() * 0.02,
            release_offset: Vector3::zeros(),
            pre,
            grip,
            manip: Manip::Carry {
                displacement: Vector3::new(heading.cos(), heading.sin(), 0.0) * dist,
                lift_m: uniform(rng, 0.03, 0.05),
            },
            arrive: 0.2,
            closed: 0.28,
            manip_end: 0.88,
        })
    }

    /// Rotating (module docs and the docs page).
    fn rotating(
        params: &GeneratorParams,
        rng: &mut impl Rng,
        scene: &Scene,
        index: &HandIndex,
        state: &mut State,
        poses: &mut ShapePoses,
    ) -> Result<Manipulation> {
        let (radius, height) = (0.04, 0.10);
        let work = params.fixation_point();
        let centre = Point3::new(
            work.x + uniform(rng, -0.02, 0.03),
            uniform(rng, -0.04, 0.04),
            0.5 * height,
        );
        let object_start = Isometry3::from_parts(
            Translation3::from(centre.coords),
            UnitQuaternion::identity(),
        );
        // Turn 60–90°, starting so that the motion is centred on the fingers pointing
        // at the robot (−x), ±10°.
        let angle = sign(rng) * uniform(rng, 60.0, 90.0).to_radians();
        let start = -0.5 * angle + uniform(rng, -10.0, 10.0).to_radians();
        let x = Vector3::new(-start.cos(), -start.sin(), 0.0);
        // The back of the hand up, tilted 2–6° so the fingers point a little down.
        let tilt = uniform(rng, 2.0, 6.0).to_radians();
        let x = x * tilt.cos() - Vector3::z() * tilt.sin();
        let r = hand_rotation(x, Vector3::z());
        // The cup axis under the palm, 4.5–5 cm distal of the wrist and 6–12 mm to the
        // ulnar side (so the thumb's base is outside the rim); the palm surface 1.5 cm
        // above the top, so that the thenar (the thumb metacarpal capsule) clears it.
        let axis_in_hand = Vector3::new(
            uniform(rng, 0.045, 0.05),
            uniform(rng, -0.012, -0.006),
            -(0.0125 + 0.015),
        );
        let top = Vector3::new(centre.x, centre.y, height);
        let grip_hand = Isometry3::from_parts(Translation3::from(top - r * axis_in_hand), r);
        let pre = PreShape {
            spread: [0.25, 0.05, -0.15, -0.35],
            spread_jitter: 0.04,
            mcp: (0.2, 0.35),
            pip: (0.1, 0.25),
            thumb_flex: (0.1, 0.3),
            thumb_abd: (0.55, 0.75),
        }
        .draw(rng);
        let obstacle = Obstacle {
            shape: ObjectShape::Cylinder {
                radius,
                length: height,
            },
            object_from_world: object_start.inverse(),
        };
        let grip = close_grasp(scene, index, &grip_hand, &pre, &obstacle, state, poses)?;
        Ok(Manipulation {
            shape: obstacle.shape,
            object_start,
            grip_hand,
            approach_offset: Vector3::z() * uniform(rng, 0.05, 0.08),
            release_offset: Vector3::zeros(),
            pre,
            grip,
            manip: Manip::Turn {
                axis_point: Point3::from(top),
                angle_rad: angle,
            },
            arrive: 0.2,
            closed: 0.28,
            manip_end: 0.88,
        })
    }
}
