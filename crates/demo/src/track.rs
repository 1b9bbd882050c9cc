//! Step 2 of the pipeline: the robot sees the scene and tracks the person from the
//! images alone.
//!
//! Every frame of the [`Scene`] is rendered as a stereo pair by `mocap-pf`'s
//! simulator (the person in the full 18-DOF `human_upper_body.urdf`, behind the table,
//! in a cluttered room) and handed to [`mocap_pf::OnlineTracker`] — the image
//! pipeline, the skin blobs and the particle filter of paper 04 on its 14-DOF model,
//! with no initial pose: the filter starts spread over a prior around where a seated
//! person is expected. The right elbow, wrist and palm of the estimate (the model's
//! `r_elbow` and `r_wrist` points and its right-hand entity) are the trajectories the
//! recognition gets (the elbow and one of the others, [`crate::HandPoint`]); the
//! rendered configuration gives their truth, for the report only.

use crate::error::{Error, Result};
use crate::scene::{Scene, SceneParams};
use mocap_pf::eval::EvalConfig;
use mocap_pf::sim::{RoomParams, SimParams, Simulator};
use mocap_pf::{FilterParams, FrameOutput, OnlineTracker, RgbImage, StereoBlobParams, UpperBody};
use nalgebra::Point3;
use oac_core::rng::item_seed;
use robot_model::Model;
use std::time::Instant;

/// The robot's cameras, the room and the tracker.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerSetup {
    /// The stereo head and the image formation (mocap-pf's defaults).
    pub sim: SimParams,
    /// The room, with the table between the robot and the person.
    pub room: RoomParams,
    /// The particle filter: mocap-pf's settings chosen on its training sequences, the
    /// prior centred on the seated person's expected place.
    pub filter: FilterParams,
    /// The blob stage.
    pub blobs: StereoBlobParams,
    /// Feed the estimate back to the blob stage.
    pub feedback: bool,
}

impl TrackerSetup {
    /// The demo's setup for a scene with `params`: mocap-pf's protocol settings
    /// (`EvalConfig::new(false)`: 1 000 particles, its cues and noise), the prior
    /// around the seated pelvis (x = `person_x_m`, z = 0.57 m, facing the cameras), a
    /// room with five furniture boxes and the table's near edge at 1.55 m.
    pub fn new(params: &SceneParams) -> Self {
        let config = EvalConfig::new(false);
        let mut filter = config.filter;
        filter.prior.base_centre = Point3::new(params.person_x_m, 0.0, 0.57);
        Self {
            sim: config.sim,
            room: RoomParams {
                wall_distance_m: 4.2,
                clutter: 5,
                skin_distractors: 0,
                table_at_m: Some(1.55),
            },
            filter,
            blobs: config.blobs,
            feedback: config.blob_feedback,
        }
    }
}

/// Index of the right palm in mocap-pf's entities ([`mocap_pf::model::ENTITY_POINTS`]).
const RIGHT_PALM: usize = 1;

/// One tracked frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackedFrame {
    /// The tracked right elbow (world, m).
    pub elbow: Point3<f64>,
    /// The tracked right wrist (world, m).
    pub wrist: Point3<f64>,
    /// The true right elbow (world, m; for the report).
    pub true_elbow: Point3<f64>,
    /// The true right wrist (world, m; for the report).
    pub true_wrist: Point3<f64>,
    /// The tracked right palm: the estimate's `r_palm` entity, the centre of the
    /// palm's shapes (world, m).
    pub palm: Point3<f64>,
    /// The right hand's skin blob triangulated by the blob stage this frame (world, m;
    /// `None`: not observed).
    pub palm_blob: Option<Point3<f64>>,
    /// The true right palm entity (world, m; for the report).
    pub true_palm: Point3<f64>,
}

/// The tracking of a whole scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracked {
    /// Per frame.
    pub frames: Vec<TrackedFrame>,
    /// Per frame, the estimate (the tracker model's configuration).
    pub estimates: Vec<Vec<f64>>,
    /// Wall time of the tracking (image pipeline, blobs, filter; s), not the rendering.
    pub track_s: f64,
    /// Wall time of the rendering (s): the cameras' work, not the robot's.
    pub render_s: f64,
}

/// Renders and tracks `scene`, whose configurations are of `render_model` (the
/// generator's). `on_frame(k, left, right, output, tracked)` sees every frame's images,
/// tracker output and tracked arm (e.g. to recognise online or to log them) before the
/// next frame is rendered.
///
/// # Errors
/// [`Error::Model`] if a model lacks the elbow and wrist points; component errors;
/// whatever `on_frame` returns.
pub fn track_scene<F>(
    scene: &Scene,
    render_model: &Model,
    setup: &TrackerSetup,
    seed: u64,
    mut on_frame: F,
) -> Result<Tracked>
where
    F: FnMut(usize, &RgbImage, &RgbImage, &FrameOutput, &TrackedFrame) -> Result<()>,
{
    let render_body = UpperBody::from_model(render_model.clone())?;
    let tracker_body = UpperBody::paper()?;
    let mut sim = Simulator::new(
        &render_body,
        setup.sim.clone(),
        setup.room,
        item_seed(seed, 1),
    )?;
    let mut tracker = OnlineTracker::new(
        tracker_body.clone(),
        sim.rig().clone(),
        setup.filter.clone(),
        setup.blobs,
        setup.feedback,
        item_seed(seed, 2),
    )?;
    let points = |m: &Model| -> Result<[usize; 2]> {
        let get = |n: &str| {
            m.point_index(n).map_err(|_| Error::Model {
                reason: format!("model {} has no point {n}", m.name()),
            })
        };
        Ok([get("r_elbow")?, get("r_wrist")?])
    };
    let (render_points, tracker_points) = (points(render_model)?, points(tracker_body.model())?);
    let (mut render_ws, mut tracker_state) = (
        render_body.new_workspace(),
        tracker_body.model().new_state(),
    );
    let (mut left, mut right) = (RgbImage::default(), RgbImage::default());
    let mut out = Tracked {
        frames: Vec::with_capacity(scene.len()),
        estimates: Vec::with_capacity(scene.len()),
        track_s: 0.0,
        render_s: 0.0,
    };
    for (k, q) in scene.configurations.iter().enumerate() {
        let t = Instant::now();
        sim.render(q, k as u64, &mut left, &mut right)?;
        out.render_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        let frame = tracker.track(&left, &right)?;
        out.track_s += t.elapsed().as_secs_f64();
        render_body.pose(q, &mut render_ws)?;
        let true_entities = render_body.entities(&render_ws)?;
        let render_state = render_ws.state();
        tracker_body
            .model()
            .forward(&frame.estimate.mean, &mut tracker_state)?;
        let at = |m: &Model, s: &robot_model::State, p: usize| m.point_position(s, p);
        let tracked = TrackedFrame {
            elbow: at(tracker_body.model(), &tracker_state, tracker_points[0])?,
            wrist: at(tracker_body.model(), &tracker_state, tracker_points[1])?,
            true_elbow: at(render_model, render_state, render_points[0])?,
            true_wrist: at(render_model, render_state, render_points[1])?,
            palm: frame.entities[RIGHT_PALM],
            palm_blob: frame.blobs[RIGHT_PALM],
            true_palm: true_entities[RIGHT_PALM],
        };
        on_frame(k, &left, &right, &frame, &tracked)?;
        out.frames.push(tracked);
        out.estimates.push(frame.estimate.mean);
    }
    Ok(out)
}
