//! The joint demo end to end (issue #10), short: a recogniser trained on a small
//! tracked training scene, then a scene of two pointing movements rendered, tracked,
//! recognised online and answered by the robot, all logged to one MCAP file. The full
//! run with random positions is `cargo xtask demo` (docs/results/demo.md).

#![allow(clippy::unwrap_used)]

use oac_core::McapReader;
use oac_demo::{Demo, DemoConfig, FrameRecord, McapLog, PointingEvent, SceneParams};

#[test]
fn a_person_points_and_the_robot_reaches_there() {
    let mut config = DemoConfig {
        scene: SceneParams {
            lead_out_s: 1.0,
            ..SceneParams::default()
        },
        ..DemoConfig::default()
    };
    // Three rounds of the 3 × 3 raster instead of six (the test's time). With two, one
    // movement of this scene was reported 12 frames before the hand came to rest, 15 cm
    // off (on the calibration scenes 11–25, with the best frame's position: 5.4 cm mean
    // and a false detection with two rounds, 4.6 cm with three, 4.3 cm with six; with
    // the position from the best frame to the report: 3.9 cm with three or six).
    config.recognizer.train_repetitions = 3;
    let demo = Demo::train(&config).unwrap();
    let events = [
        PointingEvent {
            table_uv: [0.7, 0.3],
            seed: 41,
        },
        PointingEvent {
            table_uv: [0.4, 0.8],
            seed: 42,
        },
    ];
    let tracker = mocap_pf::UpperBody::paper().unwrap();
    let mut log = McapLog::new(tracker.model(), config.scene.rate_hz, 5).unwrap();
    let mut reported = Vec::new();
    let run = demo
        .run(&events, 43, |f: &FrameRecord<'_>| {
            if let Some((d, m)) = f.reported {
                assert_eq!(d.report_frame, f.frame);
                assert!(m.start_frame > f.frame);
                reported.push(f.frame);
            }
            log.record(f)
        })
        .unwrap();
    let o = &run.outcome;
    // Every movement detected once, nothing else.
    assert_eq!(o.detected_rate(), 1.0, "{o:?}");
    assert!(o.false_detections.is_empty(), "{:?}", run.detections);
    assert_eq!(reported.len(), 2);
    // The position from tracked data: within 10 cm (the region is 80 × 30 cm; the full
    // run, with twice the training data, reaches 4.97 cm mean over six events; measured
    // here: 5.8 and 9.2 cm, the second reported 4 frames before the hand came to rest;
    // 5.1 and 11.7 cm with the best frame's position alone).
    let err = o.position_err_mean_m().unwrap();
    assert!(err < 0.10, "position error {err} m: {o:?}");
    // Reported around the hand's coming to rest, well before the arm is lowered.
    for e in &o.events {
        let delay = e.delay_frames.unwrap();
        assert!((-10..=15).contains(&delay), "delay {delay}: {o:?}");
    }
    // The robot ends its synthesised reach at the recovered position.
    assert_eq!(run.moves.len(), 2);
    for m in &run.moves {
        assert!(m.reach.error_m < 0.02, "reach error {} m", m.reach.error_m);
        let d = &run.detections[m.detection];
        if !m.clamped {
            assert!((m.goal[0] - d.table_point.x).abs() < 1e-12);
        }
    }
    assert!(run.pipeline_fps() > 0.0 && run.render_s > 0.0);

    // One MCAP file holds it all.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("demo.mcap");
    log.write(&run, demo.library(), &path).unwrap();
    let r = McapReader::open(&path).unwrap();
    let n = run.scene.len();
    for (topic, count) in [
        ("/camera/left/image", n.div_ceil(5)),
        ("/camera/right/image", n.div_ceil(5)),
        ("/tracked/skeleton", n),
        ("/tracked/arm", n),
        ("/tracked/joint_states", n),
        ("/robot/joint_states", n),
        ("/robot/palm", n),
        ("/detections", 2),
        ("/truth/events", 2),
    ] {
        assert_eq!(r.message_count(topic).unwrap(), count, "{topic}");
    }
    let robot = r.read_trajectory("/robot/joint_states").unwrap();
    assert_eq!(robot.dim(), 7);
    let names = r.channel_names("/robot/joint_states").unwrap().unwrap();
    assert_eq!(names.len(), 7);
    let joints = r.read_trajectory("/tracked/joint_states").unwrap();
    assert_eq!(joints.dim(), 14);
}
