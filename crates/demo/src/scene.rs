//! The scene of the demo: a seated person behind a table, facing the robot's stereo
//! head, who points at several table positions with idle motion in between.
//!
//! The person's movements are phmm's seated pointing generator
//! (`phmm::dataset::Generator`, calibrated to papers 02/03; its
//! [`phmm::dataset::Recording::joints`]) on `human_upper_body.urdf`. The generator's
//! frame has the pelvis at the origin facing +x with the table region in front; the
//! scene turns it to face the cameras of `mocap-pf`'s simulator (at the world origin,
//! looking along +x): `world_from_person = T(person_x, 0, 0) · R_z(π)`.
//!
//! Between the pointing movements the person idles: the configuration blends from the
//! end of one movement to the start of the next with a minimum-jerk profile, and the
//! trunk and both arms sway slowly (one sinusoid per joint, 0.15–0.45 Hz with a random
//! phase, amplitude [`SceneParams::idle_sway_rad`], faded in and out with `sin²` so
//! the junctions stay smooth). Every draw comes from the scene's seed.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use oac_core::rng::item_rng;
use phmm::dataset::{Action, Generator, GeneratorParams};
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// The generator settings of the demo: phmm's calibrated defaults, recorded at 25 Hz,
/// the table top at `mocap-pf`'s 0.74 m, and the person at ease at the table: between
/// movements both forearms rest on the table edge (rest pose: shoulder flexion 0.35,
/// abduction 0.15, elbow 1.2 rad; phmm's default lets the arms hang beside the chair,
/// where the table would hide the hands from the robot), so the hands need not lift
/// over the edge (elbow lift 0.3 rad instead of 1.6, shoulder −0.1 instead of −0.75).
/// The person shows the robot a place, so the pointing is held: 0.65 s instead of
/// phmm's 0.24 s (duration 2.6 s with phase fractions rest 0.05, reach 0.30, hold
/// 0.25, return 0.30 — reach and return last 0.78 s, as phmm's 0.76 s).
pub fn generator_params() -> GeneratorParams {
    GeneratorParams {
        rate_hz: 25.0,
        duration_s: 2.6,
        phase_fractions: [0.05, 0.30, 0.25, 0.30],
        table_height_m: 0.74,
        rest_arm_rad: [0.35, 0.15, 0.0, 1.2, 0.0, 0.0],
        elbow_lift_rad: 0.3,
        shoulder_lift_rad: -0.1,
        ..GeneratorParams::default()
    }
}

/// One pointing movement of the script.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointingEvent {
    /// Table parameter `(u, v)` ∈ [0, 1]² of the pointed-at position (phmm's table
    /// region: `u` across, `v` away from the person).
    pub table_uv: [f64; 2],
    /// Repetition seed of the movement (phmm's per-repetition variation).
    pub seed: u64,
}

/// A script of `n` pointing events at table parameters drawn uniformly from
/// `[0, 1]²`, each with its own repetition seed; everything from `seed`.
pub fn random_events(n: usize, seed: u64) -> Vec<PointingEvent> {
    let mut rng = item_rng(seed, 0);
    (0..n)
        .map(|k| PointingEvent {
            table_uv: [rng.random_range(0.0..=1.0), rng.random_range(0.0..=1.0)],
            seed: oac_core::rng::item_seed(seed, 1 + k as u64),
        })
        .collect()
}

/// Settings of [`Scene::build`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SceneParams {
    /// Frame rate (Hz; the cameras': 25). The generator must record at this rate.
    pub rate_hz: f64,
    /// Distance of the person's pelvis from the cameras along the viewing axis (m).
    pub person_x_m: f64,
    /// Idle time before the first movement (s; the tracker initialises meanwhile).
    pub lead_in_s: f64,
    /// Idle time between movements (s).
    pub idle_s: f64,
    /// Idle time after the last movement (s).
    pub lead_out_s: f64,
    /// Amplitude of the idle sway of each trunk and arm joint (rad).
    pub idle_sway_rad: f64,
}

impl Default for SceneParams {
    /// 25 Hz; the person 2.5 m from the cameras (behind `mocap-pf`'s table at 1.55 m,
    /// whose far edge is then 25 cm in front of the pelvis); 3 s lead-in, 2.5 s
    /// between movements, 1.5 s lead-out; idle sway 0.05 rad (3°).
    fn default() -> Self {
        Self {
            rate_hz: 25.0,
            person_x_m: 2.5,
            lead_in_s: 3.0,
            idle_s: 2.5,
            lead_out_s: 1.5,
            idle_sway_rad: 0.05,
        }
    }
}

impl SceneParams {
    /// [`Error::InvalidParameter`] for a non-positive rate or distance, or a negative
    /// or non-finite time or amplitude.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [("rate_hz", self.rate_hz), ("person_x_m", self.person_x_m)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        for (name, v) in [
            ("lead_in_s", self.lead_in_s),
            ("idle_s", self.idle_s),
            ("lead_out_s", self.lead_out_s),
            ("idle_sway_rad", self.idle_sway_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        Ok(())
    }

    /// `world_from_person`: the generator's frame placed facing the cameras.
    pub fn world_from_person(&self) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(self.person_x_m, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
        )
    }
}

/// The truth of one pointing movement in the scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EventTruth {
    /// The script's table parameter.
    pub table_uv: [f64; 2],
    /// The pointed-at table point (world, m).
    pub table_point: Point3<f64>,
    /// First frame of the movement (the hand leaves the rest pose).
    pub start_frame: usize,
    /// Frame at which the pointing hand comes to rest (the hold begins).
    pub rest_frame: usize,
    /// Last frame of the hold.
    pub hold_end_frame: usize,
    /// Last frame of the movement (back at rest).
    pub end_frame: usize,
}

/// A built scene: the configuration of every frame and the events' truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Per frame, the configuration of the generator's model (`human_upper_body.urdf`,
    /// 18 DOF, the model's DOF order), placed in the world.
    pub configurations: Vec<Vec<f64>>,
    /// The pointing movements, in order.
    pub events: Vec<EventTruth>,
    /// Frame rate (Hz).
    pub rate_hz: f64,
    /// The generator's frame in the world.
    pub world_from_person: Isometry3<f64>,
}

impl Scene {
    /// Builds the scene of `events` (module docs) with `generator` (which must record
    /// at `params.rate_hz`); the idle sway draws from `seed`.
    ///
    /// # Errors
    /// [`Error::Empty`] without events; [`Error::InvalidParameter`] for bad settings or
    /// a generator at another rate; generator and kinematics errors (e.g. a table
    /// parameter outside [0, 1]).
    pub fn build(
        generator: &Generator,
        events: &[PointingEvent],
        params: &SceneParams,
        seed: u64,
    ) -> Result<Scene> {
        params.check()?;
        if events.is_empty() {
            return Err(Error::Empty {
                what: "pointing events",
            });
        }
        let rate = generator.params().rate_hz;
        if (rate - params.rate_hz).abs() > 1e-9 {
            return Err(Error::InvalidParameter {
                name: "generator rate_hz",
                value: rate,
                reason: "the generator must record at the scene's frame rate",
            });
        }
        let model = generator.model();
        let sway_dofs = sway_dofs(model)?;
        let frames = |s: f64| (s * params.rate_hz).round() as usize;
        let recordings = events
            .iter()
            .map(|e| generator.record(Action::Pointing, e.table_uv, e.seed))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        let mut person: Vec<Vec<f64>> = Vec::new();
        let mut truth = Vec::with_capacity(events.len());
        let mut rng = item_rng(seed, 0);
        let mut previous: Option<Vec<f64>> = None;
        for (k, (event, rec)) in events.iter().zip(&recordings).enumerate() {
            let first = rec
                .joints
                .sample(0)
                .ok_or(Error::Empty { what: "recording" })?;
            let idle = if k == 0 {
                frames(params.lead_in_s)
            } else {
                frames(params.idle_s)
            };
            let from = previous.clone().unwrap_or_else(|| first.to_vec());
            idle_segment(
                &from,
                first,
                idle,
                params,
                &sway_dofs,
                &mut rng,
                &mut person,
            );
            let start = person.len();
            person.extend(rec.joints.samples().map(<[f64]>::to_vec));
            let end = person.len() - 1;
            let at = |t_s: f64| (start + frames(t_s)).min(end);
            let p = rec.table_point;
            truth.push(EventTruth {
                table_uv: event.table_uv,
                table_point: params.world_from_person() * Point3::new(p[0], p[1], p[2]),
                start_frame: start,
                rest_frame: at(rec.hold_s[0]),
                hold_end_frame: at(rec.hold_s[1]),
                end_frame: end,
            });
            previous = person.last().cloned();
        }
        if let Some(last) = previous {
            idle_segment(
                &last,
                &last,
                frames(params.lead_out_s),
                params,
                &sway_dofs,
                &mut rng,
                &mut person,
            );
        }
        let place = params.world_from_person();
        // The base yaw is kept continuous (the placed Euler angles would jump by 2π
        // where the person, facing the cameras at yaw π, turns across it).
        let yaw = model.dof_index("base_rz")?;
        let mut reference = std::f64::consts::PI;
        let configurations = person
            .into_iter()
            .map(|mut q| {
                robot_model::place_configuration(model, &mut q, &place)?;
                let tau = std::f64::consts::TAU;
                q[yaw] += tau * ((reference - q[yaw]) / tau).round();
                reference = q[yaw];
                Ok(q)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Scene {
            configurations,
            events: truth,
            rate_hz: params.rate_hz,
            world_from_person: place,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.configurations.len()
    }

    /// Whether the scene has no frames (never, for a built scene).
    pub fn is_empty(&self) -> bool {
        self.configurations.is_empty()
    }

    /// Whether frame `k` lies outside every pointing movement (an idle frame).
    pub fn is_idle(&self, k: usize) -> bool {
        !self
            .events
            .iter()
            .any(|e| (e.start_frame..=e.end_frame).contains(&k))
    }
}

/// The trunk and arm DOF that sway while idle.
fn sway_dofs(model: &robot_model::Model) -> Result<Vec<usize>> {
    const SWAY: [&str; 10] = [
        "base_rz",
        "base_ry",
        "r_shoulder_flex",
        "r_shoulder_abd",
        "r_shoulder_rot",
        "r_elbow_flex",
        "l_shoulder_flex",
        "l_shoulder_abd",
        "l_shoulder_rot",
        "l_elbow_flex",
    ];
    SWAY.iter()
        .map(|n| model.dof_index(n).map_err(Error::from))
        .collect()
}

/// Appends `n` idle frames blending from `from` to `to` (minimum jerk) with the sway
/// (module docs); the frame after the last is `to`.
fn idle_segment(
    from: &[f64],
    to: &[f64],
    n: usize,
    params: &SceneParams,
    sway_dofs: &[usize],
    rng: &mut impl rand::Rng,
    out: &mut Vec<Vec<f64>>,
) {
    let waves: Vec<(f64, f64)> = sway_dofs
        .iter()
        .map(|_| {
            (
                rng.random_range(0.15..0.45),
                rng.random_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect();
    for i in 0..n {
        let s = i as f64 / n as f64;
        let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let fade = (std::f64::consts::PI * s).sin().powi(2);
        let t = i as f64 / params.rate_hz;
        let mut q: Vec<f64> = from
            .iter()
            .zip(to)
            .map(|(a, b)| a + (b - a) * blend)
            .collect();
        for (&k, &(f, phase)) in sway_dofs.iter().zip(&waves) {
            q[k] += params.idle_sway_rad * fade * (std::f64::consts::TAU * f * t + phase).sin();
        }
        out.push(q);
    }
}
