//! Step 2 of the demo: the person tracked from the rendered stereo images alone
//! (mocap-pf's online tracker, no initial pose), on a short scene with one pointing
//! movement.

#![allow(clippy::unwrap_used)]

use oac_demo::{
    generator_params, track_scene, Error, PointingEvent, Scene, SceneParams, TrackerSetup,
};
use phmm::dataset::Generator;

#[test]
fn the_right_arm_is_tracked_from_the_images() {
    let g = Generator::new(generator_params()).unwrap();
    let params = SceneParams {
        lead_in_s: 2.0,
        lead_out_s: 0.5,
        ..SceneParams::default()
    };
    let events = [PointingEvent {
        table_uv: [0.6, 0.6],
        seed: 5,
    }];
    let scene = Scene::build(&g, &events, &params, 2).unwrap();
    let mut setup = TrackerSetup::new(&params);
    setup.filter.particles = 1000;
    let mut seen = Vec::new();
    let tracked = track_scene(&scene, g.model(), &setup, 3, |k, left, right, out, arm| {
        assert!(arm.wrist.coords.iter().all(|c| c.is_finite()));
        assert_eq!((left.width(), left.height()), (320, 240));
        assert_eq!(right.as_slice().len(), left.as_slice().len());
        assert_eq!(out.estimate.mean.len(), 14);
        seen.push(k);
        Ok(())
    })
    .unwrap();
    assert_eq!(seen, (0..scene.len()).collect::<Vec<_>>());
    assert_eq!(tracked.frames.len(), scene.len());
    assert!(tracked.track_s > 0.0 && tracked.render_s > 0.0);
    // After a second to initialise, the wrist and elbow are tracked to a few cm
    // (measured: 5.0 and 5.1 cm median with the protocol's 1 000 particles;
    // mocap-pf's hands: 3–5 cm median on its own sequences).
    let mut wrist: Vec<f64> = tracked.frames[25..]
        .iter()
        .map(|f| (f.wrist - f.true_wrist).norm())
        .collect();
    let mut elbow: Vec<f64> = tracked.frames[25..]
        .iter()
        .map(|f| (f.elbow - f.true_elbow).norm())
        .collect();
    wrist.sort_by(f64::total_cmp);
    elbow.sort_by(f64::total_cmp);
    let median = |v: &[f64]| v[v.len() / 2];
    assert!(median(&wrist) < 0.08, "wrist median {} m", median(&wrist));
    assert!(median(&elbow) < 0.08, "elbow median {} m", median(&elbow));
    // An error from the callback stops the run and is returned.
    let stopped = track_scene(&scene, g.model(), &setup, 3, |k, _, _, _, _| {
        if k == 2 {
            Err(Error::Empty { what: "test" })
        } else {
            Ok(())
        }
    });
    assert!(matches!(stopped, Err(Error::Empty { what: "test" })));
}
