//! Synthetic magnetic-tracker recordings of the five object-manipulation actions of
//! paper 07 (§III, §V): four 6-DOF sensors (chest, back of the right hand, thumb tip,
//! index tip), performed by simulated people in the paper's 12 conditions, annotated
//! per frame with the seven motor primitives. `docs/martinez2008-primitives.md` lists
//! every parameter and why it is plausible.
//!
//! **Scene** (world frame: z up, metres). A table of height 0.72 or 0.88 m; the object
//! (a cup-sized box, 5–8 cm wide per person's objects) at one of two places on it; the
//! demonstrator stands facing the object area at 0°, 30° or 60° around it (Fig. 1), so
//! 2 × 2 × 3 = 12 conditions. Each person performs each action once per condition:
//! 10 people × 12 conditions = 120 samples per action, as in the paper.
//!
//! **Movements** are built in task space from the primitives of
//! [`crate::labels::Action::primitives`], each a minimum-jerk transition of the hand's
//! pose (position, orientation by slerp) and of the finger posture between key poses:
//! - *approach*: from the hand's rest beside the hip to just before the object, along a
//!   curved path (the person's via-point offset), the hand pre-shaping on the way
//!   (aperture opens beyond the object's width, Jeannerod 1984);
//! - *grasp*: the last centimetres to contact while the fingers close on the object;
//! - *rotate*: the hand turns the object about the vertical (60–120° by person);
//! - *push forward* / *push side*: the hand translates the object 15–25 cm along the
//!   table, away from the body or sideways, the hand flat or — for some people —
//!   curled much like a grasp; in *move to the side* the same sideways primitive follows
//!   a grasp and the object is lifted a little (2–10 cm by person);
//! - *remove*: the empty hand withdraws to rest; *remove with object*: the hand lifts
//!   the object 12–25 cm and draws it towards the body.
//!
//! The trunk leans towards far objects and sways a little; the chest sensor follows it.
//!
//! **Variation.** Per person (drawn once from the generator seed): body height (chest
//! height, reach), speed, path curvature, hand-orientation offsets, amplitudes (push
//! distance, lift heights, rotation angle), grip margin, the hand shape used for
//! pushing, the side-push direction. Per repetition: durations, amplitudes and
//! orientations jitter around the person's values; the hand annotation of primitive
//! boundaries is off by up to ±2 frames (annotators are not exact). Sensor noise: the
//! Nest of Birds' static accuracy (1.5 mm, 0.3° on the hand and chest, 2.5 mm on the
//! cable-loaded finger sensors) plus rare magnetic spikes (1–3 cm for 1–2 frames, the
//! "noise peaks" the paper's median filter removes).
//!
//! No confusion is designed in or out: the push-side / move-side and short-grasp
//! difficulties of the paper come from what the actions share (the side movement, the
//! grasp orientation) and from people's styles.

use crate::error::{check_positive, Error, Result};
use crate::features::SensorRecording;
use crate::labels::{Action, Primitive};
use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use oac_core::rng::{item_rng, item_seed};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Sensor names, in pose order.
pub const SENSORS: [&str; 4] = ["chest", "hand", "thumb", "index"];

/// One of the 12 recording conditions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// Table height index (0: 0.72 m, 1: 0.88 m).
    pub height: usize,
    /// Object location index (0: near the front edge, 1: farther in and to the left).
    pub location: usize,
    /// Demonstrator position index (0: 0°, 1: 30°, 2: 60° around the object area).
    pub position: usize,
}

impl Condition {
    /// All 12 conditions, height slowest, position fastest.
    pub fn all() -> Vec<Condition> {
        let mut v = Vec::with_capacity(12);
        for height in 0..2 {
            for location in 0..2 {
                for position in 0..3 {
                    v.push(Condition {
                        height,
                        location,
                        position,
                    });
                }
            }
        }
        v
    }
}

/// Generator settings (validated by [`GeneratorParams::check`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GeneratorParams {
    /// Sampling rate of the tracker (Hz).
    pub rate_hz: f64,
    /// Number of simulated people.
    pub people: usize,
    /// Table heights (m), by [`Condition::height`].
    pub table_heights_m: [f64; 2],
    /// Object positions on the table (m, table frame: x away from the front edge, y to
    /// the left), by [`Condition::location`].
    pub object_xy_m: [[f64; 2]; 2],
    /// Demonstrator positions around the object area (deg), by [`Condition::position`].
    pub positions_deg: [f64; 3],
    /// Distance of the demonstrator's feet from the object area's centre (m).
    pub stand_distance_m: f64,
    /// σ of the position noise of chest and hand sensors (m).
    pub noise_m: f64,
    /// σ of the position noise of the finger sensors (m).
    pub finger_noise_m: f64,
    /// σ of the orientation noise (rad).
    pub noise_rad: f64,
    /// Probability per frame and sensor of a magnetic spike.
    pub spike_probability: f64,
    /// Largest annotation error of a primitive boundary (frames).
    pub annotation_jitter_frames: usize,
}

impl Default for GeneratorParams {
    fn default() -> Self {
        GeneratorParams {
            rate_hz: 30.0,
            people: 10,
            table_heights_m: [0.72, 0.88],
            object_xy_m: [[0.25, 0.0], [0.40, 0.15]],
            positions_deg: [0.0, 30.0, 60.0],
            stand_distance_m: 0.55,
            noise_m: 0.0015,
            finger_noise_m: 0.0025,
            noise_rad: 0.3f64.to_radians(),
            spike_probability: 0.005,
            annotation_jitter_frames: 2,
        }
    }
}

impl GeneratorParams {
    /// Checks every setting.
    pub fn check(&self) -> Result<()> {
        let finite_pos = check_positive;
        finite_pos("rate_hz", self.rate_hz)?;
        finite_pos("stand_distance_m", self.stand_distance_m)?;
        for h in self.table_heights_m {
            finite_pos("table_heights_m", h)?;
        }
        if self.people == 0 {
            return Err(Error::Empty { what: "people" });
        }
        for (name, v, max) in [
            ("noise_m", self.noise_m, 0.05),
            ("finger_noise_m", self.finger_noise_m, 0.05),
            ("noise_rad", self.noise_rad, 0.2),
            ("spike_probability", self.spike_probability, 0.5),
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    what: name,
                    value: v,
                });
            }
            if !(0.0..=max).contains(&v) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be non-negative and not absurdly large",
                });
            }
        }
        if let Some(v) = self
            .object_xy_m
            .iter()
            .flatten()
            .chain(&self.positions_deg)
            .find(|v| !v.is_finite())
        {
            return Err(Error::NonFinite {
                what: "scene geometry",
                value: *v,
            });
        }
        Ok(())
    }
}

/// A simulated person's style (drawn once per person).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Person {
    /// Body height (m).
    pub height_m: f64,
    /// Speed factor (durations divide by it).
    pub speed: f64,
    /// Via-point offset of approach and retreat paths, person frame (m: forward, left,
    /// up).
    pub curvature_m: [f64; 3],
    /// Hand-orientation offset (rad, about the hand's x, y, z).
    pub wrist_rad: [f64; 3],
    /// Push distance (m).
    pub push_m: f64,
    /// Lift when picking up (m).
    pub lift_pick_m: f64,
    /// Lift when moving to the side (m).
    pub lift_move_m: f64,
    /// Rotation angle (rad).
    pub rotate_rad: f64,
    /// Extra opening of the hand over the object width at peak aperture (m).
    pub grip_margin_m: f64,
    /// Hand shape when pushing: 0 flat, 1 curled like a grasp.
    pub push_curl: f64,
    /// Side-push direction: +1 to the person's left, −1 to the right.
    pub side_sign: f64,
    /// Object width this person's objects have (m).
    pub object_width_m: f64,
    /// Grasp style: 0 from the side (thumb up), 1 from above (palm down).
    pub grasp_top: f64,
    /// How much the hand orientation of a side push resembles the person's grasp
    /// (0: palm towards the push, 1: as when grasping).
    pub push_orient: f64,
    /// Duration of the grasp primitive at speed 1 (s).
    pub grasp_s: f64,
    /// Where the sensors sit on this person (gloves and straps fit differently):
    /// `segment_from_sensor` of the chest, back-of-hand, thumb and index sensors.
    pub mounts: [Isometry3<f64>; 4],
}

fn gauss<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// A random sensor placement: σ `shift_m` per axis, σ `tilt_deg` per axis.
fn mount<R: Rng + ?Sized>(rng: &mut R, shift_m: f64, tilt_deg: f64) -> Isometry3<f64> {
    let t = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * shift_m;
    let r = Vector3::new(gauss(rng), gauss(rng), gauss(rng)) * tilt_deg.to_radians();
    Isometry3::from_parts(Translation3::from(t), UnitQuaternion::from_scaled_axis(r))
}

impl Person {
    /// Draws a person from `rng` (module docs).
    pub fn draw<R: Rng + ?Sized>(rng: &mut R) -> Person {
        let u = |rng: &mut R, a: f64, b: f64| a + (b - a) * rng.random::<f64>();
        Person {
            height_m: u(rng, 1.60, 1.90),
            speed: u(rng, 0.75, 1.30),
            curvature_m: [
                0.03 * gauss(rng),
                0.05 * gauss(rng),
                0.04 + 0.03 * gauss(rng),
            ],
            wrist_rad: [0.20 * gauss(rng), 0.15 * gauss(rng), 0.20 * gauss(rng)],
            push_m: u(rng, 0.15, 0.25),
            lift_pick_m: u(rng, 0.12, 0.25),
            lift_move_m: u(rng, 0.02, 0.10),
            rotate_rad: u(rng, 60.0, 120.0).to_radians(),
            grip_margin_m: u(rng, 0.015, 0.04),
            push_curl: rng.random::<f64>().powf(1.5),
            side_sign: if rng.random::<f64>() < 0.7 { 1.0 } else { -1.0 },
            object_width_m: u(rng, 0.05, 0.08),
            grasp_top: rng.random::<f64>(),
            push_orient: rng.random::<f64>().powf(1.5),
            grasp_s: u(rng, 0.25, 0.7),
            mounts: [
                mount(rng, 0.01, 2.0),
                mount(rng, 0.005, 5.0),
                mount(rng, 0.003, 8.0),
                mount(rng, 0.003, 8.0),
            ],
        }
    }
}

/// One recorded demonstration: the sensors and the per-frame primitive annotation.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Who.
    pub person: usize,
    /// In which condition.
    pub condition: Condition,
    /// What.
    pub action: Action,
    /// The four sensors ([`SENSORS`]).
    pub recording: SensorRecording,
    /// The annotated primitive of every frame (with the annotator's boundary error).
    pub primitives: Vec<Primitive>,
}

/// Finger posture: index flexion and thumb opposition in `[0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Fingers {
    flex: f64,
    oppose: f64,
}

impl Fingers {
    fn lerp(a: Fingers, b: Fingers, s: f64) -> Fingers {
        Fingers {
            flex: a.flex + (b.flex - a.flex) * s,
            oppose: a.oppose + (b.oppose - a.oppose) * s,
        }
    }

    /// Index and thumb tip poses in the hand frame (x along the fingers, y towards the
    /// thumb, z out of the back of the hand; origin at the back-of-hand sensor).
    fn tips(self) -> (Isometry3<f64>, Isometry3<f64>) {
        // Index: from its knuckle, 8 cm, curling towards the palm (−z) with flexion.
        let theta = self.flex * 1.6;
        let knuckle = Vector3::new(0.07, 0.025, -0.015);
        let index = knuckle + Vector3::new(theta.cos(), 0.0, -theta.sin()) * 0.08;
        let index_rot = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), theta);
        // Thumb: from its base, 6 cm, swinging from abducted (open) to opposed under
        // the index (closed).
        let base = Vector3::new(0.02, 0.045, -0.03);
        let open = Vector3::new(0.75, 0.55, -0.35).normalize();
        let closed = Vector3::new(0.75, -0.25, -0.6).normalize();
        let dir = (open * (1.0 - self.oppose) + closed * self.oppose).normalize();
        let thumb = base + dir * 0.06;
        let thumb_rot = UnitQuaternion::rotation_between(&Vector3::x(), &dir)
            .unwrap_or_else(UnitQuaternion::identity);
        (
            Isometry3::from_parts(Translation3::from(index), index_rot),
            Isometry3::from_parts(Translation3::from(thumb), thumb_rot),
        )
    }

    /// Thumb–index tip distance (m).
    fn aperture(self) -> f64 {
        let (i, t) = self.tips();
        (i.translation.vector - t.translation.vector).norm()
    }

    /// The closing posture whose aperture is `width` (bisection along the grip line).
    fn gripping(width: f64) -> Fingers {
        let at = |g: f64| Fingers {
            flex: 0.15 + 0.55 * g,
            oppose: g,
        };
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if at(mid).aperture() > width {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        at(0.5 * (lo + hi))
    }
}

const RELAXED: Fingers = Fingers {
    flex: 0.35,
    oppose: 0.3,
};
const FLAT: Fingers = Fingers {
    flex: 0.05,
    oppose: 0.55,
};

/// A key pose of the hand: world pose of the back-of-hand sensor and the fingers.
#[derive(Debug, Clone, Copy)]
struct Key {
    hand: Isometry3<f64>,
    fingers: Fingers,
    /// Trunk lean towards the object (rad).
    lean: f64,
}

/// One primitive: from the previous key to `to`, through an optional via offset.
struct Segment {
    primitive: Primitive,
    to: Key,
    duration_s: f64,
    via: Vector3<f64>,
    /// The finger posture peaks here halfway (pre-shaping), if given.
    finger_peak: Option<Fingers>,
    /// Rotation of the hand about the vertical through this point (rotate).
    pivot: Option<(Point3<f64>, f64)>,
}

fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

fn bump(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    let b = s * (1.0 - s);
    64.0 * b * b * b
}

/// The generator: the scene, the people, and the recording of demonstrations.
#[derive(Debug, Clone)]
pub struct Generator {
    params: GeneratorParams,
    people: Vec<Person>,
}

impl Generator {
    /// A generator whose people are drawn from `seed`.
    pub fn new(params: GeneratorParams, seed: u64) -> Result<Generator> {
        params.check()?;
        let people = (0..params.people)
            .map(|p| Person::draw(&mut item_rng(seed, p as u64)))
            .collect();
        Ok(Generator { params, people })
    }

    /// The settings.
    pub fn params(&self) -> &GeneratorParams {
        &self.params
    }

    /// The people's styles.
    pub fn people(&self) -> &[Person] {
        &self.people
    }

    /// Records `person` performing `action` in `condition`; all randomness of the
    /// repetition from `seed`.
    pub fn demonstrate(
        &self,
        person: usize,
        condition: Condition,
        action: Action,
        seed: u64,
    ) -> Result<Demonstration> {
        let p = self.people.get(person).ok_or(Error::InvalidParameter {
            name: "person",
            value: person as f64,
            reason: "no such person",
        })?;
        let prm = &self.params;
        if condition.height > 1 || condition.location > 1 || condition.position > 2 {
            return Err(Error::InvalidParameter {
                name: "condition",
                value: (condition.height * 100 + condition.location * 10 + condition.position)
                    as f64,
                reason: "height and location in 0..2, position in 0..3",
            });
        }
        let mut rng = item_rng(seed, 0);
        let mut noise_rng = item_rng(seed, 1);
        let jit = |rng: &mut rand_chacha::ChaCha8Rng, s: f64| 1.0 + s * gauss(rng).clamp(-2.5, 2.5);
        // Scene: the object, the person's stance and frame.
        let table_h = prm.table_heights_m[condition.height];
        let [ox, oy] = prm.object_xy_m[condition.location];
        let object_w = p.object_width_m;
        let object = Point3::new(ox, oy, table_h + 0.5 * 0.09);
        let angle = prm.positions_deg[condition.position].to_radians();
        // The person stands on a circle around the object area's centre, facing it.
        let centre = Point3::new(0.32, 0.07, 0.0);
        let feet = Point3::new(
            centre.x - prm.stand_distance_m * angle.cos(),
            centre.y - prm.stand_distance_m * angle.sin(),
            0.0,
        );
        let yaw = (object.y - feet.y).atan2(object.x - feet.x);
        let person_rot = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
        let fwd = person_rot * Vector3::x();
        let left = person_rot * Vector3::y();
        let up = Vector3::z();
        let chest_h = 0.72 * p.height_m;
        let chest0 = feet + up * chest_h;
        let shoulder = chest0 - left * 0.19 + up * 0.06;
        let reach = 0.44 * p.height_m;
        // Hand orientations (columns: fingers x, thumb side y, back of hand z).
        let frame = |x: Vector3<f64>, z: Vector3<f64>| -> UnitQuaternion<f64> {
            let x = x.normalize();
            let z = (z - x * x.dot(&z)).normalize();
            let y = z.cross(&x);
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_basis_unchecked(&[x, y, z]))
        };
        let wrist = UnitQuaternion::from_euler_angles(
            p.wrist_rad[0] * jit(&mut rng, 0.3),
            p.wrist_rad[1] * jit(&mut rng, 0.3),
            p.wrist_rad[2] * jit(&mut rng, 0.3),
        );
        // Rest: fingers down, back of the hand outwards.
        let rest_rot = frame(-up + fwd * 0.1, -left);
        // Side grasp: fingers forward-down, thumb up, back of the hand outwards.
        let grasp_dir = (object - shoulder).normalize();
        let side_grasp = frame(grasp_dir - up * 0.35, -left - up * 0.2);
        let top_grasp = frame(grasp_dir * 0.5 - up * 0.85, up + grasp_dir * 0.3);
        let top = (p.grasp_top + 0.1 * gauss(&mut rng)).clamp(0.0, 1.0);
        let grasp_base = side_grasp.slerp(&top_grasp, top);
        let grasp_rot = wrist * grasp_base;
        // Pushing forward: palm forward, fingers towards the left and down.
        let pf_rot = wrist * frame(left * 0.8 - up * 0.6 + fwd * 0.2, -fwd);
        // Pushing sideways: palm towards the push direction, fingers forward-down.
        let side = left * p.side_sign;
        let ps_rot = wrist * frame(fwd - up * 0.5, -side).slerp(&grasp_base, p.push_orient);
        // The back-of-hand sensor sits ≈ 4 cm above the palm centre (dorsal).
        let at = |palm: Point3<f64>, rot: UnitQuaternion<f64>| -> Isometry3<f64> {
            let dorsal = rot * Vector3::z();
            Isometry3::from_parts(Translation3::from(palm.coords + dorsal * 0.04), rot)
        };
        let lean_for = |target: &Point3<f64>| -> f64 {
            let d = (target - shoulder).norm();
            ((d - 0.8 * reach) * 1.5).clamp(0.0, 0.35)
        };
        let rest_palm = chest0 + fwd * 0.05 - left * 0.22 - up * 0.45;
        let rest = Key {
            hand: at(rest_palm, rest_rot),
            fingers: RELAXED,
            lean: 0.0,
        };
        // Contact points: grasp the object from the person's side; push from behind or
        // from the far side of the push direction.
        let w = object_w * jit(&mut rng, 0.05);
        let half = 0.5 * w + 0.035;
        let grip = Fingers::gripping(w);
        let open = Fingers::gripping(w + p.grip_margin_m * jit(&mut rng, 0.2));
        let open = Fingers {
            flex: (open.flex - 0.1).max(0.0),
            oppose: (open.oppose - 0.15).max(0.0),
        };
        let push_hand = Fingers::lerp(FLAT, grip, p.push_curl);
        let grasp_palm = object
            - grasp_dir
                .component_mul(&Vector3::new(1.0, 1.0, 0.0))
                .normalize()
                * half;
        let pre_grasp = grasp_palm - grasp_dir * 0.03 + up * 0.02;
        let pf_palm = object - fwd * half;
        let ps_palm = object - side * half;
        let dur = |base: f64, rng: &mut rand_chacha::ChaCha8Rng| base / p.speed * jit(rng, 0.12);
        let via = |rng: &mut rand_chacha::ChaCha8Rng| -> Vector3<f64> {
            let c = p.curvature_m;
            (fwd * c[0] + left * c[1] + up * c[2]) * jit(rng, 0.3)
        };
        let push_len = p.push_m * jit(&mut rng, 0.12);
        let key = |palm: Point3<f64>, rot: UnitQuaternion<f64>, fingers: Fingers| Key {
            hand: at(palm, rot),
            fingers,
            lean: lean_for(&palm),
        };
        let mut segs: Vec<Segment> = Vec::new();
        let approach_to = match action {
            Action::PushForward => key(pf_palm - fwd * 0.03, pf_rot, push_hand),
            Action::PushSide => key(ps_palm - side * 0.03, ps_rot, push_hand),
            _ => key(pre_grasp, grasp_rot, open),
        };
        let approach_dist =
            (approach_to.hand.translation.vector - rest.hand.translation.vector).norm();
        segs.push(Segment {
            primitive: Primitive::Approach,
            to: approach_to,
            duration_s: dur(0.55 + 0.9 * approach_dist, &mut rng),
            via: via(&mut rng),
            finger_peak: None,
            pivot: None,
        });
        let grasped = key(grasp_palm, grasp_rot, grip);
        let grasp_seg = |rng: &mut rand_chacha::ChaCha8Rng| Segment {
            primitive: Primitive::Grasp,
            to: grasped,
            duration_s: dur(p.grasp_s, rng),
            via: Vector3::zeros(),
            finger_peak: None,
            pivot: None,
        };
        match action {
            Action::PickUp => {
                segs.push(grasp_seg(&mut rng));
                let lifted = object + up * p.lift_pick_m * jit(&mut rng, 0.15)
                    - fwd * 0.12
                    - grasp_dir
                        .component_mul(&Vector3::new(1.0, 1.0, 0.0))
                        .normalize()
                        * half;
                segs.push(Segment {
                    primitive: Primitive::RemoveWithObject,
                    to: Key {
                        hand: at(lifted, grasp_rot),
                        fingers: grip,
                        lean: 0.5 * lean_for(&lifted),
                    },
                    duration_s: dur(1.3, &mut rng),
                    via: up * 0.02,
                    finger_peak: None,
                    pivot: None,
                });
            }
            Action::Rotate => {
                segs.push(grasp_seg(&mut rng));
                let angle = p.rotate_rad * jit(&mut rng, 0.12);
                let turned_rot =
                    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle) * grasp_rot;
                let turned_palm = object
                    + UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle)
                        * (grasp_palm - object);
                segs.push(Segment {
                    primitive: Primitive::Rotate,
                    to: key(turned_palm, turned_rot, grip),
                    duration_s: dur(1.2 + 0.5 * angle, &mut rng),
                    via: Vector3::zeros(),
                    finger_peak: None,
                    pivot: Some((object, angle)),
                });
                segs.push(self.retreat(&rest, dur(1.1, &mut rng), via(&mut rng)));
            }
            Action::PushForward => {
                segs.push(Segment {
                    primitive: Primitive::PushForward,
                    to: key(pf_palm + fwd * push_len, pf_rot, push_hand),
                    duration_s: dur(0.6 + 2.5 * push_len, &mut rng),
                    via: Vector3::zeros(),
                    finger_peak: None,
                    pivot: None,
                });
                segs.push(self.retreat(&rest, dur(1.1, &mut rng), via(&mut rng)));
            }
            Action::PushSide => {
                segs.push(Segment {
                    primitive: Primitive::PushSide,
                    to: key(ps_palm + side * push_len, ps_rot, push_hand),
                    duration_s: dur(0.6 + 2.5 * push_len, &mut rng),
                    via: Vector3::zeros(),
                    finger_peak: None,
                    pivot: None,
                });
                segs.push(self.retreat(&rest, dur(1.1, &mut rng), via(&mut rng)));
            }
            Action::MoveSide => {
                segs.push(grasp_seg(&mut rng));
                let lift = p.lift_move_m * jit(&mut rng, 0.25);
                segs.push(Segment {
                    primitive: Primitive::PushSide,
                    to: key(grasp_palm + side * push_len, grasp_rot, grip),
                    duration_s: dur(0.7 + 2.5 * push_len, &mut rng),
                    via: up * lift,
                    finger_peak: None,
                    pivot: None,
                });
                segs.push(self.retreat(&rest, dur(1.1, &mut rng), via(&mut rng)));
            }
        }
        // Pre-shaping: the approach to a grasp opens the hand beyond the object width.
        if let Some(first) = segs.first_mut() {
            if matches!(action, Action::PickUp | Action::Rotate | Action::MoveSide) {
                first.finger_peak = Some(Fingers {
                    flex: (open.flex - 0.05).max(0.0),
                    oppose: (open.oppose - 0.1).max(0.0),
                });
            }
        }
        self.render(
            person,
            condition,
            action,
            &rest,
            &segs,
            chest0,
            person_rot,
            &mut rng,
            &mut noise_rng,
        )
    }

    fn retreat(&self, rest: &Key, duration_s: f64, via: Vector3<f64>) -> Segment {
        Segment {
            primitive: Primitive::Remove,
            to: *rest,
            duration_s,
            via,
            finger_peak: None,
            pivot: None,
        }
    }

    /// Samples the segments at the tracker rate, adds the trunk, fingers and noise.
    #[allow(clippy::too_many_arguments)]
    fn render(
        &self,
        person: usize,
        condition: Condition,
        action: Action,
        rest: &Key,
        segs: &[Segment],
        chest0: Point3<f64>,
        person_rot: UnitQuaternion<f64>,
        rng: &mut rand_chacha::ChaCha8Rng,
        noise_rng: &mut rand_chacha::ChaCha8Rng,
    ) -> Result<Demonstration> {
        let prm = &self.params;
        let dt = 1.0 / prm.rate_hz;
        let mut times = Vec::new();
        let mut labels = Vec::new();
        let mut poses: Vec<Isometry3<f64>> = Vec::new();
        let mut from = *rest;
        let mut t_now = 0.0;
        let mut frame = 0usize;
        let sway_phase = std::f64::consts::TAU * rng.random::<f64>();
        let left = person_rot * Vector3::y();
        let mut boundaries = Vec::new();
        for seg in segs {
            let n = ((seg.duration_s * prm.rate_hz).round() as usize).max(2);
            for k in 0..n {
                let s = (k + 1) as f64 / n as f64;
                let m = min_jerk(s);
                let mut pos = from.hand.translation.vector
                    + (seg.to.hand.translation.vector - from.hand.translation.vector) * m
                    + seg.via * bump(s);
                let mut rot = from.hand.rotation.slerp(&seg.to.hand.rotation, m);
                if let Some((pivot, angle)) = seg.pivot {
                    // Turn about the vertical through the object.
                    let r = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle * m);
                    let start = from.hand.translation.vector - pivot.coords;
                    pos = pivot.coords + r * start;
                    rot = r * from.hand.rotation;
                }
                let fingers = match seg.finger_peak {
                    Some(peak) => {
                        // Open to the peak over the first 70 %, then close to the target.
                        if s < 0.7 {
                            Fingers::lerp(from.fingers, peak, min_jerk(s / 0.7))
                        } else {
                            Fingers::lerp(peak, seg.to.fingers, min_jerk((s - 0.7) / 0.3))
                        }
                    }
                    None => Fingers::lerp(from.fingers, seg.to.fingers, m),
                };
                let lean = from.lean + (seg.to.lean - from.lean) * m;
                let hand = Isometry3::from_parts(Translation3::from(pos), rot);
                // Chest: leans forward about the hips (1 m below), sways ±1 cm.
                let t = t_now + k as f64 * dt;
                // About the person's left axis: the chest tips forward (left × up = fwd).
                let lean_rot =
                    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(left), lean);
                let hip = chest0 - Vector3::z() * (chest0.z - 1.0).max(0.3);
                let chest_pos = hip
                    + lean_rot * (chest0 - hip)
                    + left * 0.01 * (0.5 * std::f64::consts::TAU * t + sway_phase).sin();
                let chest = Isometry3::from_parts(
                    Translation3::from(chest_pos.coords),
                    lean_rot * person_rot,
                );
                let (index, thumb) = fingers.tips();
                let m = &self.people[person].mounts;
                poses.extend_from_slice(&[
                    chest * m[0],
                    hand * m[1],
                    hand * thumb * m[2],
                    hand * index * m[3],
                ]);
                times.push(frame as f64 * dt);
                labels.push(seg.primitive);
                frame += 1;
            }
            boundaries.push(frame);
            t_now += n as f64 * dt;
            from = seg.to;
        }
        // Annotation: every boundary between primitives off by up to ±jitter frames.
        let j = prm.annotation_jitter_frames as i64;
        if j > 0 {
            let mut annotated = labels.clone();
            for w in boundaries.windows(2) {
                let (b, next_end) = (w[0] as i64, w[1] as i64);
                let shift = rng.random_range(-j..=j);
                let nb = (b + shift).clamp(1, next_end - 1).max(1);
                if nb < b {
                    // The next primitive starts earlier.
                    for f in nb..b {
                        annotated[f as usize] = labels[b as usize];
                    }
                } else {
                    for f in b..nb {
                        annotated[f as usize] = labels[(b - 1) as usize];
                    }
                }
            }
            labels = annotated;
        }
        // Sensor noise and spikes.
        for (k, pose) in poses.iter_mut().enumerate() {
            let sensor = k % 4;
            let sigma = if sensor >= 2 {
                prm.finger_noise_m
            } else {
                prm.noise_m
            };
            let mut dp = Vector3::new(gauss(noise_rng), gauss(noise_rng), gauss(noise_rng)) * sigma;
            let dr =
                Vector3::new(gauss(noise_rng), gauss(noise_rng), gauss(noise_rng)) * prm.noise_rad;
            if noise_rng.random::<f64>() < prm.spike_probability {
                let dir = Vector3::new(gauss(noise_rng), gauss(noise_rng), gauss(noise_rng))
                    .try_normalize(1e-12)
                    .unwrap_or_else(Vector3::x);
                dp += dir * (0.01 + 0.02 * noise_rng.random::<f64>());
            }
            pose.translation.vector += dp;
            pose.rotation = UnitQuaternion::from_scaled_axis(dr) * pose.rotation;
        }
        let recording = SensorRecording::new(SENSORS, times, poses)?;
        Ok(Demonstration {
            person,
            condition,
            action,
            recording,
            primitives: labels,
        })
    }

    /// Every person × condition × action once (the paper's 10 × 12 × 5 = 600
    /// demonstrations), in parallel; demonstration `k` (person-major, then condition,
    /// then action) draws from `item_seed(seed, k)`, so the data do not depend on the
    /// thread count.
    pub fn dataset(&self, seed: u64) -> Result<Vec<Demonstration>> {
        let conditions = Condition::all();
        let items: Vec<(usize, Condition, Action)> = (0..self.people.len())
            .flat_map(|p| {
                conditions
                    .iter()
                    .flat_map(move |&c| Action::ALL.iter().map(move |&a| (p, c, a)))
            })
            .collect();
        items
            .par_iter()
            .enumerate()
            .map(|(k, &(p, c, a))| self.demonstrate(p, c, a, item_seed(seed, k as u64)))
            .collect()
    }
}
