//! Projective data association (`gepf::projective`): correspondences along the
//! camera's rays on rendered depth, convergence of gradient tracking with them, the
//! search radius, thread independence in the GEPF and bad input.

#![allow(clippy::unwrap_used)]

mod common;

use common::capture;

use gepf::{
    ArticulatedBody, DepthParams, DepthSensor, Error, Gepf, GepfParams, GradientTracker, IcpParams,
    ProjectiveAssociation, ProjectiveParams,
};
use nalgebra::Point3;

fn pose(body: &ArticulatedBody) -> Vec<f64> {
    common::pose(
        body,
        &[
            ("r_shoulder_abd", 0.6),
            ("r_elbow_flex", 0.9),
            ("l_shoulder_flex", 0.4),
            ("l_elbow_flex", 0.8),
            ("r_hip_flex", 0.3),
            ("r_knee_flex", 0.4),
        ],
    )
}

/// The noise-free-laterally sensor of these tests.
fn sensor(body: &ArticulatedBody, depth_sigma_m: f64) -> DepthSensor {
    common::sensor(body, depth_sigma_m, 0.0)
}

/// At the true pose on noise-free points, a point is matched with the hit of its own
/// (rendered) pixel: on its own link almost always, and within a rendered pixel's
/// footprint (1 cm at 2.5 m with every second pixel, f = 300 px) of itself.
#[test]
fn at_the_true_pose_points_match_their_own_surface() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let mut s = sensor(&body, 0.0);
    let frame = capture(&body, &mut s, &q, 1);
    let a =
        ProjectiveAssociation::new(body.model(), s.camera(), ProjectiveParams::default()).unwrap();
    assert_eq!(a.render_camera().width(), 256);
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    let mut pairs = Vec::new();
    a.correspondences(&body, &ws, &frame.points, &mut a.scratch(), &mut pairs)
        .unwrap();
    assert_eq!(pairs.len(), frame.points.len());
    let mut same_link = 0;
    let mut far = 0;
    for (c, &link) in pairs.iter().zip(&frame.links) {
        same_link += usize::from(c.link == link);
        let model = ws.state().link_pose(c.link).unwrap() * c.local;
        // Depth steps at occluding edges may put the pixel's hit on another surface.
        far += usize::from((model - c.observed).norm() > 0.012);
    }
    let n = pairs.len();
    assert!(same_link * 100 > 97 * n, "{same_link} of {n} on their link");
    assert!(far * 100 < 3 * n, "{far} of {n} farther than 1.2 cm");
}

/// From the true pose on noise-free rendered data the association is consistent:
/// three rounds keep every joint within 2° (measured 1.1°, in the twist of the nearly
/// straight left leg: the points are matched at the rendered pixels' centres, half a
/// rendered pixel from their own rays, and point-to-point residuals let a weakly
/// observable DOF slide; closest points stay exact here). The association is meant
/// for depth-dominated noise with the noise metric (next test).
#[test]
fn from_the_true_pose_it_stays_near_it() {
    let body = ArticulatedBody::full_body().unwrap();
    let q_true = pose(&body);
    let mut s = sensor(&body, 0.0);
    let frame = capture(&body, &mut s, &q_true, 2);
    let mut q = q_true.clone();
    let mut tracker = GradientTracker::new(&body, IcpParams::default()).unwrap();
    tracker
        .set_projective(Some(
            ProjectiveAssociation::new(
                body.model(),
                s.camera(),
                ProjectiveParams {
                    depth_gate_m: 0.03,
                    ..ProjectiveParams::default()
                },
            )
            .unwrap(),
        ))
        .unwrap();
    let report = tracker.track(&body, &frame.points, &mut q).unwrap();
    for k in 0..body.dof() {
        let limit = if k < 3 { 0.002 } else { 2f64.to_radians() };
        assert!(
            (q[k] - q_true[k]).abs() < limit,
            "DOF {k}: {}",
            q[k] - q_true[k]
        );
    }
    assert!(report.mean_sq_residual.sqrt() < 0.01, "{report:?}");
}

/// Points farther than the search radius from the silhouette get no correspondence;
/// nearer ones are matched with a body pixel.
#[test]
fn the_search_radius_bounds_the_matches() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let s = sensor(&body, 0.0);
    let a = ProjectiveAssociation::new(
        body.model(),
        s.camera(),
        ProjectiveParams {
            downsample: 4,
            search_radius_px: 3,
            depth_gate_m: f64::INFINITY,
        },
    )
    .unwrap();
    let mut ws = body.new_workspace();
    body.pose(&q, &mut ws).unwrap();
    // Above the highest point of the body (the top of the head; a rendered pixel is
    // 4 sensor pixels, 2.5 m / 150 px ≈ 1.7 cm): 3 cm higher is within 2 rendered
    // pixels of the silhouette, 20 cm higher 12, beyond the radius of 3.
    let mut s = s;
    let frame = capture(&body, &mut s, &q, 3);
    let top = frame
        .points
        .iter()
        .copied()
        .max_by(|a, b| a.z.total_cmp(&b.z))
        .unwrap();
    let mut pairs = Vec::new();
    let mut scratch = a.scratch();
    a.correspondences(
        &body,
        &ws,
        &[top + nalgebra::Vector3::z() * 0.2],
        &mut scratch,
        &mut pairs,
    )
    .unwrap();
    assert!(pairs.is_empty());
    a.correspondences(
        &body,
        &ws,
        &[top + nalgebra::Vector3::z() * 0.03],
        &mut scratch,
        &mut pairs,
    )
    .unwrap();
    assert_eq!(pairs.len(), 1);
}

#[test]
fn the_filter_with_projective_association_does_not_depend_on_the_thread_count() {
    let body = ArticulatedBody::full_body().unwrap();
    let q = pose(&body);
    let mut s = sensor(&body, 0.05);
    let frames: Vec<_> = (0..3).map(|k| capture(&body, &mut s, &q, k)).collect();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let params = GepfParams {
                    particles: 6,
                    ..GepfParams::default()
                };
                let mut pf = Gepf::new(body.clone(), params, &q, 5).unwrap();
                pf.set_projective(Some(
                    ProjectiveAssociation::new(
                        body.model(),
                        s.camera(),
                        ProjectiveParams::default(),
                    )
                    .unwrap(),
                ))
                .unwrap();
                frames
                    .iter()
                    .map(|f| pf.step(&f.points).unwrap())
                    .collect::<Vec<_>>()
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_input_is_an_error() {
    let body = ArticulatedBody::full_body().unwrap();
    let s = sensor(&body, 0.0);
    assert!(matches!(
        ProjectiveAssociation::new(
            body.model(),
            s.camera(),
            ProjectiveParams {
                downsample: 0,
                ..ProjectiveParams::default()
            }
        ),
        Err(Error::InvalidParameter { .. })
    ));
    let upper = ArticulatedBody::upper_body().unwrap();
    let a =
        ProjectiveAssociation::new(upper.model(), s.camera(), ProjectiveParams::default()).unwrap();
    let mut tracker = GradientTracker::new(&body, IcpParams::default()).unwrap();
    assert!(matches!(
        tracker.set_projective(Some(a)),
        Err(Error::Model { .. })
    ));
}

/// The association's purpose: on the §5 noise (15 cm in depth, 1 cm laterally), with
/// the residuals weighted by that noise (`set_metric`), gradient tracking of the arm
/// from 10° off ends nearer the truth than with closest points (measured over 8 noise
/// draws: 4.4° against 6.5° with closest points and Euclidean residuals, 7.0° with
/// closest points and the metric; projective association with Euclidean residuals is
/// worst, 24.5°, as the noisy depth then dominates).
#[test]
fn with_the_noise_metric_it_beats_closest_points_on_depth_noise() {
    let body = ArticulatedBody::full_body().unwrap();
    let q_true = pose(&body);
    let camera =
        DepthSensor::look_at(Point3::new(0.0, 0.0, 1.2), Point3::new(2.5, 0.0, 0.9)).unwrap();
    let mut s = DepthSensor::new(
        body.model().clone(),
        DepthParams {
            depth_sigma_m: 0.15,
            lateral_sigma_m: 0.01,
            ..DepthParams::default()
        },
        camera,
    )
    .unwrap();
    let arm: Vec<usize> = [
        "r_shoulder_flex",
        "r_shoulder_abd",
        "r_shoulder_rot",
        "r_elbow_flex",
    ]
    .iter()
    .map(|n| body.model().dof_index(n).unwrap())
    .collect();
    let free: Vec<usize> = arm
        .iter()
        .map(|k| 6 + body.joint_dofs().iter().position(|d| d == k).unwrap())
        .collect();
    let fixed: Vec<usize> = (0..body.dof()).filter(|k| !free.contains(k)).collect();
    let r = s
        .camera()
        .world_from_camera()
        .rotation
        .to_rotation_matrix()
        .into_inner();
    let metric =
        r * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
            1.0,
            1.0,
            (0.01f64 / 0.15).powi(2),
        )) * r.transpose();
    let frames: Vec<_> = (0..8u64)
        .map(|seed| capture(&body, &mut s, &q_true, 100 + seed))
        .collect();
    let mean_error = |projective: bool, weighted: bool| {
        let mut total = 0.0;
        for (seed, frame) in frames.iter().enumerate() {
            let mut q = q_true.clone();
            for (i, &k) in arm.iter().enumerate() {
                q[k] += if (i + seed) % 2 == 0 { 10f64 } else { -10.0 }.to_radians();
            }
            let mut t = GradientTracker::new(&body, IcpParams::default()).unwrap();
            t.set_fixed(&fixed).unwrap();
            if weighted {
                t.set_metric(Some(metric)).unwrap();
            }
            if projective {
                t.set_projective(Some(
                    ProjectiveAssociation::new(
                        body.model(),
                        s.camera(),
                        ProjectiveParams::default(),
                    )
                    .unwrap(),
                ))
                .unwrap();
            }
            t.track(&body, &frame.points, &mut q).unwrap();
            total += arm
                .iter()
                .map(|&k| (q[k] - q_true[k]).abs().to_degrees())
                .sum::<f64>()
                / 4.0;
        }
        total / frames.len() as f64
    };
    let ours = mean_error(true, true);
    let closest = mean_error(false, false).min(mean_error(false, true));
    assert!(
        ours < closest && ours < 6.0,
        "projective {ours:.2}° vs closest {closest:.2}°"
    );
}
