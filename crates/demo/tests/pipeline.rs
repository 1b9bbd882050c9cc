//! The pipeline's bookkeeping: matching detections with the scene's events, the
//! robot's goal grid and joint timeline, and the MCAP log's base64.

#![allow(clippy::unwrap_used)]

use nalgebra::{Isometry3, Point3};
use oac_demo::log::base64;
use oac_demo::{
    goal_grid, match_detections, DemoRun, Detection, Error, EventTruth, Outcome, Reach, RobotMove,
    Scene, ROBOT_REGION,
};

fn event(start: usize, rest: usize, end: usize, x: f64) -> EventTruth {
    EventTruth {
        table_uv: [0.5, 0.5],
        table_point: Point3::new(x, 0.0, 0.74),
        start_frame: start,
        rest_frame: rest,
        hold_end_frame: rest + 10,
        end_frame: end,
    }
}

fn detection(first: usize, report: usize, x: f64) -> Detection {
    Detection {
        first_frame: first,
        last_frame: report,
        best_frame: first,
        report_frame: report,
        table_uv: [0.5, 0.5],
        table_point: Point3::new(x, 0.0, 0.74),
        log_ratio_per_frame: 10.0,
    }
}

fn scene(events: Vec<EventTruth>, frames: usize) -> Scene {
    Scene {
        configurations: vec![vec![]; frames],
        events,
        rate_hz: 25.0,
        world_from_person: Isometry3::identity(),
    }
}

#[test]
fn detections_are_matched_with_the_movement_their_first_window_overlaps() {
    let s = scene(vec![event(10, 40, 70, 2.0), event(100, 130, 160, 2.1)], 220);
    let history = 16;
    let detections = [
        detection(5, 20, 9.0),    // before the first movement: false
        detection(35, 44, 2.03),  // the first movement's: 3 cm off, reported 4 after rest
        detection(80, 82, 9.0),   // in the first's last window (70 + 15): a duplicate
        detection(176, 177, 2.1), // after the second's last window (ends 160 + 15): false
    ];
    let o: Outcome = match_detections(&s, &detections, history);
    assert_eq!(o.false_detections, vec![0, 2, 3]);
    assert_eq!(o.events[0].detection, Some(1));
    assert!((o.events[0].position_err_m.unwrap() - 0.03).abs() < 1e-12);
    assert_eq!(o.events[0].delay_frames, Some(4));
    assert_eq!(o.events[1].detection, None);
    assert!((o.detected_rate() - 0.5).abs() < 1e-12);
    assert!((o.position_err_mean_m().unwrap() - 0.03).abs() < 1e-12);
    assert_eq!(o.delay_mean_frames(), Some(4.0));
    // A detection in the second's last window frame belongs to it.
    let o = match_detections(&s, &[detection(174, 180, 2.1)], history);
    assert_eq!(o.events[1].detection, Some(0));
    assert!(o.false_detections.is_empty());
    // Nothing detected: no means.
    let o = match_detections(&s, &[], history);
    assert_eq!((o.position_err_mean_m(), o.detected_rate()), (None, 0.0));
}

#[test]
fn the_goal_grid_covers_the_robot_region() {
    let g = goal_grid(0.05).unwrap();
    assert_eq!(g.len(), 8 * 17);
    let ([x0, x1], [y0, y1]) = ROBOT_REGION;
    assert_eq!(g[0], [x0, y0]);
    let last = g.last().unwrap();
    assert!((last[0] - x1).abs() < 1e-12 && (last[1] - y1).abs() < 1e-12);
    for bad in [0.0, -0.1, f64::NAN, 1.0] {
        assert!(matches!(
            goal_grid(bad),
            Err(Error::InvalidParameter { .. })
        ));
    }
}

#[test]
fn the_robot_holds_home_then_each_move_then_its_last_sample() {
    let home = [0.0; 7];
    let reach = |v: f64, n: usize| Reach {
        goal: [2.0, 0.0],
        times: (0..n).map(|i| i as f64 / 25.0).collect(),
        joints: (0..n).map(|i| [v + i as f64; 7]).collect(),
        final_palm: Point3::origin(),
        error_m: 0.0,
    };
    let run = DemoRun {
        scene: scene(vec![], 12),
        tracked: vec![],
        estimates: vec![],
        scores: vec![],
        window: 12,
        detections: vec![],
        moves: vec![
            RobotMove {
                detection: 0,
                start_frame: 2,
                goal: [2.0, 0.0],
                clamped: false,
                reach: reach(10.0, 3),
            },
            RobotMove {
                detection: 1,
                start_frame: 8,
                goal: [2.0, 0.0],
                clamped: false,
                reach: reach(20.0, 2),
            },
        ],
        outcome: Outcome {
            events: vec![],
            false_detections: vec![],
        },
        track_s: 1.0,
        recognise_s: 0.5,
        plan_s: 0.5,
        render_s: 9.0,
    };
    let q: Vec<f64> = run.robot_joints(home).iter().map(|q| q[0]).collect();
    assert_eq!(
        q,
        [0.0, 0.0, 10.0, 11.0, 12.0, 12.0, 12.0, 12.0, 20.0, 21.0, 21.0, 21.0]
    );
    // 12 frames in 2 s of tracking, recognition and planning (rendering excluded).
    assert!((run.pipeline_fps() - 6.0).abs() < 1e-12);
}

/// RFC 4648 §10 test vectors.
#[test]
fn base64_matches_the_rfc_vectors() {
    for (plain, encoded) in [
        ("", ""),
        ("f", "Zg=="),
        ("fo", "Zm8="),
        ("foo", "Zm9v"),
        ("foob", "Zm9vYg=="),
        ("fooba", "Zm9vYmE="),
        ("foobar", "Zm9vYmFy"),
    ] {
        assert_eq!(base64(plain.as_bytes()), encoded);
    }
    assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
}
