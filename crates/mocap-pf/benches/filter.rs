//! Criterion benches of the particle filter: one step with N = 1000 on one thread and on
//! all threads (`mocap-pf/filter_step/1000/1thread`, `…/all`), and one particle's
//! likelihood parts (`mocap-pf/model/pose`, `mocap-pf/model/edges_320x240`). The
//! observation is synthesised from the model (edge map of a known pose, entities from
//! its forward kinematics), as in `tests/filter.rs`.

use criterion::{criterion_group, criterion_main, Criterion};
use mocap_pf::filter::{
    CueSet, FilterParams, NoiseParams, Observation, ParticleFilter, Prior, ViewObservation,
};
use mocap_pf::model::{CameraView, UpperBody};
use mocap_pf::MapRef;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};
use oac_core::{Camera, Intrinsics};
use std::hint::black_box;

const W: usize = 320;
const H: usize = 240;

fn camera(y: f64) -> Camera {
    let k = Intrinsics::new(300.0, 300.0, 160.0, 120.0).expect("valid");
    let r = Rotation3::from_matrix_unchecked(Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let pose = Isometry3::from_parts(
        Translation3::new(0.0, y, 1.4),
        UnitQuaternion::from_rotation_matrix(&r),
    );
    Camera::new(k, W as u32, H as u32, pose).expect("valid")
}

fn truth(body: &UpperBody) -> Vec<f64> {
    let mut q = body.model().neutral_configuration();
    q[0] = 2.2;
    q[2] = 0.93;
    q[3] = std::f64::consts::PI;
    q[body.model().dof_index("l_shoulder_abd").expect("dof")] = 0.5;
    q[body.model().dof_index("l_elbow_flex").expect("dof")] = 0.9;
    q
}

fn edge_map(body: &UpperBody, view: &CameraView, q: &[f64]) -> Vec<f32> {
    let mut ws = body.new_workspace();
    body.pose(q, &mut ws).expect("pose");
    body.project_edges(view, 0.5, &mut ws).expect("edges");
    let mut map = vec![0.0f32; W * H];
    for p in ws.edges() {
        let (x, y) = ((p.x + 0.5).floor(), (p.y + 0.5).floor());
        if x >= 0.0 && y >= 0.0 && (x as usize) < W && (y as usize) < H {
            map[y as usize * W + x as usize] = 1.0;
        }
    }
    map
}

fn bench(c: &mut Criterion) {
    let body = UpperBody::paper().expect("model");
    let q = truth(&body);
    let views = [
        CameraView::new(&camera(0.055), 0.1).expect("view"),
        CameraView::new(&camera(-0.055), 0.1).expect("view"),
    ];
    let maps = [
        edge_map(&body, &views[0], &q),
        edge_map(&body, &views[1], &q),
    ];
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).expect("pose");
    let entities = body.entities(&ws).expect("entities");
    let obs_views = [
        ViewObservation {
            view: &views[0],
            gradient: MapRef::new(&maps[0], W, H).expect("map"),
            foreground: None,
        },
        ViewObservation {
            view: &views[1],
            gradient: MapRef::new(&maps[1], W, H).expect("map"),
            foreground: None,
        },
    ];
    let obs = Observation {
        views: &obs_views,
        entities: entities.map(Some),
    };
    let params = FilterParams {
        particles: 1000,
        cues: Default::default(),
        cue_set: CueSet::PAPER,
        edge_spacing_px: 3.0,
        region_spacing_px: 4.0,
        velocity_factor: 0.5,
        base_velocity_factor: 0.5,
        noise: NoiseParams::default(),
        prior: Prior {
            base_centre: Point3::new(2.2, 0.0, 0.93),
            base_half_extent: [0.2, 0.2, 0.05],
            yaw_rad: std::f64::consts::PI,
            yaw_half_range_rad: 0.3,
        },
        entity_gate_m: None,
        gate_release_frames: 0,
        guided_fraction: 0.0,
        guided_step: 0.0,
    };
    c.bench_function("mocap-pf/model/pose", |b| {
        b.iter(|| body.pose(black_box(&q), &mut ws).expect("pose"))
    });
    c.bench_function("mocap-pf/model/edges_320x240", |b| {
        b.iter(|| body.project_edges(&views[0], 3.0, &mut ws).expect("edges"))
    });
    println!("edge samples per view at 3 px: {}", ws.edges().len());
    for (label, threads) in [("1thread", 1), ("all", 0)] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let mut filter = ParticleFilter::new(body.clone(), params.clone(), 1).expect("filter");
        filter.initialise_at(&q).expect("init");
        c.bench_function(&format!("mocap-pf/filter_step/1000/{label}"), |b| {
            b.iter(|| pool.install(|| filter.step(&obs).expect("step")))
        });
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
