#![allow(clippy::unwrap_used)]
//! Skin blobs (paper §III-C, §IV): connected components, per-camera tracking through an
//! occlusion and a merge, stereo matching with distractors, triangulation, identity of
//! head and hands, and the stereo pipeline on rendered masks. All inputs are scripted;
//! nothing is random.

use approx::assert_relative_eq;
use mocap_pf::blobs::{
    assign_head_and_hands, match_stereo, triangulate, Blob, BlobExtractor, BlobObservation,
    BlobParams, BlobTracker, BodyPart, StereoBlobParams, StereoBlobTracker, StereoMatchParams,
    TrackState, TrackerParams,
};
use mocap_pf::Error;
use nalgebra::{Isometry3, Point2, Point3, Translation3, UnitQuaternion, Vector2};
use oac_core::{Camera, Intrinsics, StereoRig};

/// A mask from rows of `#` (skin) and `.`; returns `(mask, width, height)`.
fn mask_from(rows: &[&str]) -> (Vec<u8>, usize, usize) {
    let w = rows[0].len();
    let mask = rows
        .iter()
        .flat_map(|r| {
            assert_eq!(r.len(), w);
            r.bytes().map(|c| u8::from(c == b'#'))
        })
        .collect();
    (mask, w, rows.len())
}

/// Discs `(cx, cy, r)` (px) rasterised by pixel centre: inside when the centre's
/// distance is at most `r`.
fn disc_mask(w: usize, h: usize, discs: &[(f64, f64, f64)]) -> Vec<u8> {
    let mut m = vec![0u8; w * h];
    for y in 0..h {
        for x in 0..w {
            let inside = discs.iter().any(|&(cx, cy, r)| {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                dx * dx + dy * dy <= r * r
            });
            m[y * w + x] = u8::from(inside);
        }
    }
    m
}

const HAND_DRAWN: [&str; 7] = [
    "###...##..", // square A (3 × 3) and square B (2 × 2)
    "###...##..",
    "###.......",
    "...#......", // an L touching A only diagonally, at (3, 3) next to (2, 2)
    "...#......",
    "...##.....",
    ".........#", // a speck
];

#[test]
fn components_of_a_hand_drawn_mask() {
    let (mask, w, h) = mask_from(&HAND_DRAWN);
    let mut ex = BlobExtractor::new();
    let blobs = ex
        .extract(&mask, w, h, &BlobParams { min_area: 1 })
        .unwrap()
        .to_vec();
    assert_eq!(blobs.len(), 3);

    // A ∪ L (8-connected through the diagonal): 9 + 4 pixels. By hand:
    // Σx = 3·(0+1+2) + (3+3+3+4) = 22, Σy = 3·(0+1+2) + (3+4+5+5) = 26,
    // Σx² = 3·(0+1+4) + (9+9+9+16) = 58, Σy² = 15 + (9+16+25+25) = 90,
    // Σxy = (0+1+2)·(0+1+2) + (9+12+15+20) = 9 + 56 = 65.
    let a = &blobs[0];
    assert_eq!(a.area, 13);
    assert_eq!(a.bbox, (0, 0, 4, 5));
    assert_relative_eq!(a.centroid.x, 22.0 / 13.0, epsilon = 1e-12);
    assert_relative_eq!(a.centroid.y, 2.0, epsilon = 1e-12);
    let n = 13.0_f64;
    assert_relative_eq!(
        a.covariance[(0, 0)],
        58.0 / n - (22.0 / n).powi(2),
        epsilon = 1e-12
    );
    assert_relative_eq!(a.covariance[(1, 1)], 90.0 / n - 4.0, epsilon = 1e-12);
    assert_relative_eq!(
        a.covariance[(0, 1)],
        65.0 / n - 2.0 * 22.0 / n,
        epsilon = 1e-12
    );
    assert_eq!((a.width(), a.height()), (5, 6));

    // Square B: area 4, centre (6.5, 0.5), variance 1/4 along each axis.
    let b = &blobs[1];
    assert_eq!(b.area, 4);
    assert_eq!(b.bbox, (6, 0, 7, 1));
    assert_relative_eq!(b.centroid.x, 6.5, epsilon = 1e-12);
    assert_relative_eq!(b.centroid.y, 0.5, epsilon = 1e-12);
    assert_relative_eq!(b.covariance[(0, 0)], 0.25, epsilon = 1e-12);
    assert_relative_eq!(b.covariance[(0, 1)], 0.0, epsilon = 1e-12);

    // The speck.
    assert_eq!(blobs[2].area, 1);
    assert_eq!(blobs[2].bbox, (9, 6, 9, 6));
    assert_eq!(blobs[2].centroid, Point2::new(9.0, 6.0));

    // Label image: k + 1 for blobs[k].
    let labels = ex.labels();
    assert_eq!(labels[0], 1); // (0, 0) in A
    assert_eq!(labels[5 * w + 4], 1); // (4, 5) in L
    assert_eq!(labels[6], 2); // (6, 0) in B
    assert_eq!(labels[6 * w + 9], 3); // the speck
    assert_eq!(labels[3], 0); // background
}

#[test]
fn specks_below_min_area_are_dropped() {
    let (mask, w, h) = mask_from(&HAND_DRAWN);
    let mut ex = BlobExtractor::new();
    let blobs = ex
        .extract(&mask, w, h, &BlobParams { min_area: 2 })
        .unwrap();
    assert_eq!(
        blobs.iter().map(|b| b.area).collect::<Vec<_>>(),
        vec![13, 4]
    );
    assert_eq!(ex.labels()[6 * w + 9], 0);
    let blobs = ex
        .extract(&mask, w, h, &BlobParams { min_area: 5 })
        .unwrap();
    assert_eq!(blobs.len(), 1);
    assert_eq!(ex.labels()[6], 0); // B dropped too
}

#[test]
fn diagonal_and_late_joins_are_one_component() {
    let mut ex = BlobExtractor::new();
    // Anti-diagonal: only the NE neighbour connects them.
    let (m, w, h) = mask_from(&[".#", "#."]);
    let b = ex.extract(&m, w, h, &BlobParams { min_area: 1 }).unwrap();
    assert_eq!(b.len(), 1);
    assert_eq!(b[0].area, 2);
    // A U and a V: two provisional labels joined in a later row.
    let (m, w, h) = mask_from(&["#.#", "#.#", "###"]);
    let b = ex.extract(&m, w, h, &BlobParams { min_area: 1 }).unwrap();
    assert_eq!((b.len(), b[0].area), (1, 7));
    let (m, w, h) = mask_from(&["#...#", ".#.#.", "..#.."]);
    let b = ex.extract(&m, w, h, &BlobParams { min_area: 1 }).unwrap();
    assert_eq!((b.len(), b[0].area), (1, 5));
    // Σx = 0 + 4 + 1 + 3 + 2 = 10, Σy = 0 + 0 + 1 + 1 + 2 = 4.
    assert_relative_eq!(b[0].centroid.x, 2.0, epsilon = 1e-12);
    assert_relative_eq!(b[0].centroid.y, 0.8, epsilon = 1e-12);
    // Two pixels with a gap between them are two blobs.
    let (m, w, h) = mask_from(&["#.#"]);
    let b = ex.extract(&m, w, h, &BlobParams { min_area: 1 }).unwrap();
    assert_eq!(b.len(), 2);
}

#[test]
fn equal_areas_are_ordered_by_their_first_pixel() {
    let (m, w, h) = mask_from(&["....##", "....##", "......", "##....", "##...."]);
    let mut ex = BlobExtractor::new();
    let b = ex.extract(&m, w, h, &BlobParams { min_area: 1 }).unwrap();
    assert_eq!(b.len(), 2);
    assert_eq!(b[0].bbox, (4, 0, 5, 1)); // first pixel in row 0
    assert_eq!(b[1].bbox, (0, 3, 1, 4));
}

#[test]
fn the_extractor_is_reusable_across_frames_and_sizes() {
    let (big, w, h) = mask_from(&HAND_DRAWN);
    let (small, ws, hs) = mask_from(&["#.", ".#"]);
    let p = BlobParams { min_area: 1 };
    let mut ex = BlobExtractor::new();
    let first = ex.extract(&big, w, h, &p).unwrap().to_vec();
    let labels_first = ex.labels().to_vec();
    let s = ex.extract(&small, ws, hs, &p).unwrap();
    assert_eq!((s.len(), s[0].area), (1, 2));
    assert_eq!(ex.size(), (2, 2));
    let again = ex.extract(&big, w, h, &p).unwrap().to_vec();
    assert_eq!(first, again);
    assert_eq!(labels_first, ex.labels());
    // An empty mask has no blobs.
    let b = ex.extract(&vec![0; w * h], w, h, &p).unwrap();
    assert!(b.is_empty());
}

#[test]
fn bad_masks_are_rejected() {
    let mut ex = BlobExtractor::new();
    let p = BlobParams::default();
    let err = ex.extract(&[1, 0, 1], 2, 2, &p).unwrap_err();
    assert!(
        matches!(
            err,
            Error::DimensionMismatch {
                expected: 4,
                got: 3,
                ..
            }
        ),
        "{err}"
    );
    assert!(matches!(
        ex.extract(&[], 0, 5, &p).unwrap_err(),
        Error::Empty { .. }
    ));
    assert!(matches!(
        ex.extract(&[], 5, 0, &p).unwrap_err(),
        Error::Empty { .. }
    ));
}

// ---------------------------------------------------------------------------------------
// Tracking
// ---------------------------------------------------------------------------------------

const W: usize = 160;
const H: usize = 120;

fn blobs_of(ex: &mut BlobExtractor, discs: &[(f64, f64, f64)]) -> Vec<Blob> {
    ex.extract(&disc_mask(W, H, discs), W, H, &BlobParams::default())
        .unwrap()
        .to_vec()
}

#[test]
fn a_track_survives_a_scripted_occlusion_on_its_predicted_path() {
    // A disc of radius 6 px moving at (2.3, 1.1) px/frame, hidden in frames 12..17.
    let truth = |t: usize| Point2::new(20.0 + 2.3 * t as f64, 30.0 + 1.1 * t as f64);
    let hidden = 12..17;
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let mut id = None;
    for t in 0..35 {
        let c = truth(t);
        let discs: Vec<_> = if hidden.contains(&t) {
            vec![]
        } else {
            vec![(c.x, c.y, 6.0)]
        };
        tr.update(&blobs_of(&mut ex, &discs)).unwrap();
        assert_eq!(tr.tracks().len(), 1, "frame {t}");
        let track = &tr.tracks()[0];
        let id0 = *id.get_or_insert(track.id);
        assert_eq!(track.id, id0, "frame {t}: the track keeps its id");
        let err = (track.position - c).norm();
        if hidden.contains(&t) {
            assert_eq!(track.state, TrackState::Predicted, "frame {t}");
            assert!(track.is_predicted() && !track.is_merged());
            assert_eq!(track.missed, t - 11);
            assert_eq!(track.blob, None);
            assert!(err < 1.0, "frame {t}: prediction {err} px from the truth");
        } else {
            assert_eq!(track.state, TrackState::Measured, "frame {t}");
            assert_eq!(track.missed, 0);
            assert!(err < 0.5, "frame {t}: centroid {err} px from the truth");
        }
        if t >= 3 {
            assert!(
                (track.velocity - Vector2::new(2.3, 1.1)).norm() < 0.3,
                "frame {t}"
            );
        }
    }
}

#[test]
fn a_track_is_deleted_after_max_missed_frames() {
    let params = TrackerParams {
        max_missed: 3,
        ..TrackerParams::default()
    };
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(params).unwrap();
    let disc = |t: usize| vec![(20.0 + 2.0 * t as f64, 40.0, 6.0)];
    for t in 0..5 {
        tr.update(&blobs_of(&mut ex, &disc(t))).unwrap();
    }
    let id0 = tr.tracks()[0].id;
    for k in 1..=3 {
        tr.update(&[]).unwrap();
        assert_eq!(tr.tracks().len(), 1);
        assert_eq!(tr.tracks()[0].missed, k);
    }
    tr.update(&[]).unwrap(); // the fourth frame without it
    assert!(tr.tracks().is_empty());
    assert!(tr.track(id0).is_none());
    tr.update(&blobs_of(&mut ex, &disc(9))).unwrap();
    assert_eq!(tr.tracks().len(), 1);
    assert!(tr.tracks()[0].id > id0, "a new track, with a new id");
    assert_eq!(tr.tracks()[0].hits, 1);
}

#[test]
fn crossing_discs_merge_without_swapping_ids() {
    // Two discs of radius 7 px crossing head-on; their centres coincide at t = 20.
    let a = |t: usize| Point2::new(30.0 + 2.5 * t as f64, 50.0 + 0.5 * t as f64);
    let b = |t: usize| Point2::new(130.0 - 2.5 * t as f64, 70.0 - 0.5 * t as f64);
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let (mut id_a, mut id_b) = (0, 0);
    let mut merged_frames = 0;
    for t in 0..41 {
        let blobs = blobs_of(&mut ex, &[(a(t).x, a(t).y, 7.0), (b(t).x, b(t).y, 7.0)]);
        tr.update(&blobs).unwrap();
        assert_eq!(tr.tracks().len(), 2, "frame {t}: no track created or lost");
        if t == 0 {
            let near_a = |id: u64| (tr.track(id).unwrap().position - a(0)).norm() < 1.0;
            let ids: Vec<u64> = tr.tracks().iter().map(|t| t.id).collect();
            (id_a, id_b) = if near_a(ids[0]) {
                (ids[0], ids[1])
            } else {
                (ids[1], ids[0])
            };
        }
        let ta = tr.track(id_a).unwrap();
        let tb = tr.track(id_b).unwrap();
        if blobs.len() == 1 {
            merged_frames += 1;
            assert_eq!(ta.state, TrackState::Merged, "frame {t}");
            assert_eq!(tb.state, TrackState::Merged, "frame {t}");
            assert_eq!((ta.blob, tb.blob), (Some(0), Some(0)));
        } else {
            assert_eq!(ta.state, TrackState::Measured, "frame {t}");
            assert_eq!(tb.state, TrackState::Measured, "frame {t}");
        }
        let (ea, eb) = ((ta.position - a(t)).norm(), (tb.position - b(t)).norm());
        assert!(ea < 1.0, "frame {t}: track A {ea} px from disc A");
        assert!(eb < 1.0, "frame {t}: track B {eb} px from disc B");
    }
    assert!(merged_frames >= 4, "{merged_frames} merged frames");
}

#[test]
fn a_small_blob_vanishing_next_to_a_large_one_is_occluded_not_merged() {
    // A hand (r = 5 px, ≈ 80 px²) 20 px beside a head (r = 12 px, ≈ 450 px²) disappears:
    // the head's blob is within the hand's gate and 450 ≈ 80 + 450 within the area
    // tolerance, but it has not grown, and its box does not contain the hand's
    // prediction, so this is an occlusion.
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let hand = |t: usize| (60.0 + 1.0 * t as f64, 60.0, 5.0);
    let head = (100.0, 60.0, 12.0);
    for t in 0..5 {
        tr.update(&blobs_of(&mut ex, &[hand(t), head])).unwrap();
    }
    let head_id = tr.tracks()[0].id; // the larger blob comes first, so its track too
    assert_eq!(
        tr.tracks()[0].area as usize,
        blobs_of(&mut ex, &[head])[0].area
    );
    for t in 5..8 {
        tr.update(&blobs_of(&mut ex, &[head])).unwrap();
        let hand_track = tr.tracks().iter().find(|k| k.id != head_id).unwrap();
        assert_eq!(hand_track.state, TrackState::Predicted, "frame {t}");
        assert!((hand_track.position.x - hand(t).0).abs() < 0.5, "frame {t}");
        assert_eq!(tr.track(head_id).unwrap().state, TrackState::Measured);
    }
}

#[test]
fn bad_tracker_input_is_rejected() {
    for bad in [
        TrackerParams {
            gate_px: 0.0,
            ..TrackerParams::default()
        },
        TrackerParams {
            velocity_smoothing: 0.0,
            ..TrackerParams::default()
        },
        TrackerParams {
            velocity_smoothing: 1.5,
            ..TrackerParams::default()
        },
        TrackerParams {
            gate_growth_px: f64::NAN,
            ..TrackerParams::default()
        },
        TrackerParams {
            merge_area_tolerance: -0.1,
            ..TrackerParams::default()
        },
    ] {
        assert!(matches!(
            BlobTracker::new(bad).unwrap_err(),
            Error::InvalidParameter { .. }
        ));
    }
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let mut ex = BlobExtractor::new();
    let mut blobs = blobs_of(&mut ex, &[(40.0, 40.0, 6.0), (100.0, 40.0, 6.0)]);
    tr.update(&blobs).unwrap();
    let before = tr.tracks().to_vec();
    blobs[1].centroid.y = f64::NAN;
    let err = tr.update(&blobs).unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 1, .. }), "{err}");
    assert_eq!(
        tr.tracks(),
        &before[..],
        "tracks unchanged by a rejected frame"
    );
}

// ---------------------------------------------------------------------------------------
// Identity
// ---------------------------------------------------------------------------------------

fn obs(x: f64, y: f64, area: f64) -> BlobObservation {
    let side = area.sqrt();
    BlobObservation {
        centroid: Point2::new(x, y),
        area,
        width: side,
        height: side,
    }
}

#[test]
fn head_is_the_highest_of_the_three_largest_and_left_is_image_right() {
    let c = [
        obs(100.0, 150.0, 300.0), // image-left hand: the person's right
        obs(160.0, 10.0, 40.0),   // small distractor above everything
        obs(160.0, 60.0, 500.0),  // head
        obs(220.0, 140.0, 280.0), // image-right hand: the person's left
    ];
    let parts = assign_head_and_hands(&c).unwrap();
    assert_eq!(parts[BodyPart::LeftHand.index()], 3);
    assert_eq!(parts[BodyPart::RightHand.index()], 0);
    assert_eq!(parts[BodyPart::Head.index()], 2);
    assert_eq!(assign_head_and_hands(&c[..2]), None);
}

// ---------------------------------------------------------------------------------------
// Stereo
// ---------------------------------------------------------------------------------------

/// 320 × 240, f = 300 px, 11 cm baseline, rectified: the world frame is the left
/// camera's (x right, y down, z forward).
fn rectified_rig() -> StereoRig {
    let k = Intrinsics::new(300.0, 300.0, 160.0, 120.0).unwrap();
    let left = Camera::new(k, 320, 240, Isometry3::identity()).unwrap();
    let right = Camera::new(k, 320, 240, Isometry3::translation(0.11, 0.0, 0.0)).unwrap();
    StereoRig::new(left, right).unwrap()
}

/// As in contour-dtw's tests: 9 cm baseline, each camera turned 0.03 rad inwards.
fn verged_rig() -> StereoRig {
    let k = Intrinsics::new(260.0, 260.0, 160.0, 120.0).unwrap();
    let cam = |x: f64, yaw: f64| {
        Camera::new(
            k,
            320,
            240,
            Isometry3::from_parts(
                Translation3::new(x, 0.0, 0.0),
                UnitQuaternion::from_euler_angles(0.0, yaw, 0.0),
            ),
        )
        .unwrap()
    };
    StereoRig::new(cam(-0.045, 0.03), cam(0.045, -0.03)).unwrap()
}

/// Head and hands in the world (m): `[left hand, right hand, head]`, the person facing
/// the rig (their left hand at +x, on the image's right).
fn body_points() -> [(Point3<f64>, f64); 3] {
    [
        (Point3::new(0.25, 0.05, 1.3), 0.05),
        (Point3::new(-0.3, 0.12, 1.45), 0.05),
        (Point3::new(0.02, -0.3, 1.5), 0.09),
    ]
}

/// The observation of a sphere of radius `r` (m) at `p` in one camera: a disc about the
/// projected centre, 1.25 times as tall as wide for the head.
fn observe(cam: &Camera, p: &Point3<f64>, r: f64, tall: bool) -> BlobObservation {
    let z = cam.camera_from_world(p).unwrap().z;
    let rp = cam.intrinsics().focal().0 * r / z;
    let (w, h) = (2.0 * rp, if tall { 2.5 * rp } else { 2.0 * rp });
    BlobObservation {
        centroid: cam.project(p).unwrap(),
        area: std::f64::consts::PI * w * h / 4.0,
        width: w,
        height: h,
    }
}

fn body_observations(rig: &StereoRig) -> (Vec<BlobObservation>, Vec<BlobObservation>) {
    body_points()
        .iter()
        .enumerate()
        .map(|(i, (p, r))| {
            (
                observe(rig.left(), p, *r, i == 2),
                observe(rig.right(), p, *r, i == 2),
            )
        })
        .unzip()
}

/// The distance (px) of `p` from the epipolar lines of all left centroids.
fn min_epipolar_distance(rig: &StereoRig, left: &[BlobObservation], p: &Point2<f64>) -> f64 {
    left.iter()
        .map(|l| rig.epipolar_distance(&l.centroid, p).unwrap())
        .fold(f64::INFINITY, f64::min)
}

fn check_stereo_matching(rig: &StereoRig) {
    let (left, right_true) = body_observations(rig);
    let params = StereoMatchParams::default();
    // A distractor of a hand's size 15 px above the left hand's epipolar line, and one
    // on that line but with the wrong sign of disparity (a point behind the rig).
    let lh = right_true[0];
    let off_line = BlobObservation {
        centroid: lh.centroid + Vector2::new(-6.0, -15.0),
        ..lh
    };
    assert!(min_epipolar_distance(rig, &left, &off_line.centroid) > 10.0);
    // Right order: distractor, right hand, distractor, head, left hand.
    let mut right = vec![off_line, right_true[1]];
    let line = rig.epipolar_line_in_right(&left[0].centroid).unwrap();
    // Walk along the line (direction (-b, a)) to 40 px right of the left-image column.
    let dir = Vector2::new(-line.y, line.x);
    let foot = left[0].centroid
        - Vector2::new(line.x, line.y)
            * (line.x * left[0].centroid.x + line.y * left[0].centroid.y + line.z);
    let s = (left[0].centroid.x + 40.0 - foot.x) / dir.x;
    let wrong_sign = BlobObservation {
        centroid: foot + dir * s,
        ..lh
    };
    assert!(
        rig.epipolar_distance(&left[0].centroid, &wrong_sign.centroid)
            .unwrap()
            < 1e-6
    );
    right.push(wrong_sign);
    right.push(right_true[2]);
    right.push(right_true[0]);
    // And a left-only blob (seen by one camera).
    let mut left_all = left.clone();
    left_all.push(obs(20.0, 220.0, 150.0));

    let pairs = match_stereo(&left_all, &right, rig, &params).unwrap();
    assert_eq!(pairs, vec![(0, 4), (1, 1), (2, 3)]);

    // Triangulating the true pairs gives the spheres' centres (noise-free).
    for (k, (p, _)) in body_points().iter().enumerate() {
        let q = triangulate(rig, &left[k].centroid, &right_true[k].centroid).unwrap();
        assert!((q - p).norm() < 1e-6, "part {k}: {} m off", (q - p).norm());
    }
    // The wrong-sign pair does not triangulate in front of the rig.
    let err = triangulate(rig, &left[0].centroid, &wrong_sign.centroid).unwrap_err();
    assert!(
        matches!(err, Error::Core(_) | Error::Degenerate { .. }),
        "{err}"
    );
}

#[test]
fn stereo_matching_on_a_rectified_rig_rejects_distractors() {
    check_stereo_matching(&rectified_rig());
}

#[test]
fn stereo_matching_on_a_verged_rig_rejects_distractors() {
    check_stereo_matching(&verged_rig());
}

#[test]
fn stereo_matching_uses_size_and_aspect_ratio() {
    // Two right candidates on the same epipolar line, both with positive disparity: the
    // one with the left blob's size and shape wins, one twice as tall loses.
    let rig = rectified_rig();
    let p = Point3::new(0.0, 0.0, 1.2);
    let l = observe(rig.left(), &p, 0.05, false);
    let r = observe(rig.right(), &p, 0.05, false);
    let tall = BlobObservation {
        centroid: r.centroid + Vector2::new(-5.0, 0.0),
        height: 2.0 * r.height,
        area: 1.5 * r.area,
        ..r
    };
    let pairs = match_stereo(&[l], &[tall, r], &rig, &StereoMatchParams::default()).unwrap();
    assert_eq!(pairs, vec![(0, 1)]);
    // The area gate: a right blob 3 times larger is not a partner at all.
    let big = BlobObservation {
        area: 3.0 * r.area,
        ..r
    };
    let pairs = match_stereo(&[l], &[big], &rig, &StereoMatchParams::default()).unwrap();
    assert!(pairs.is_empty());
}

#[test]
fn bad_stereo_input_is_rejected() {
    let rig = rectified_rig();
    let (l, r) = body_observations(&rig);
    let bad = StereoMatchParams {
        max_epipolar_px: 0.0,
        ..StereoMatchParams::default()
    };
    assert!(matches!(
        match_stereo(&l, &r, &rig, &bad).unwrap_err(),
        Error::InvalidParameter {
            name: "max_epipolar_px",
            ..
        }
    ));
    let bad = StereoMatchParams {
        max_area_ratio: 0.5,
        ..StereoMatchParams::default()
    };
    assert!(matches!(
        match_stereo(&l, &r, &rig, &bad).unwrap_err(),
        Error::InvalidParameter { .. }
    ));
    let mut nan = r.clone();
    nan[2].centroid.x = f64::NAN;
    let p = StereoMatchParams::default();
    assert!(matches!(
        match_stereo(&l, &nan, &rig, &p).unwrap_err(),
        Error::NonFinite { index: 2, .. }
    ));
    let mut zero = l.clone();
    zero[1].area = 0.0;
    assert!(matches!(
        match_stereo(&zero, &r, &rig, &p).unwrap_err(),
        Error::Degenerate { .. }
    ));
    assert!(triangulate(&rig, &Point2::new(f64::NAN, 1.0), &Point2::new(1.0, 1.0)).is_err());
    // No blobs: no pairs.
    assert!(match_stereo(&[], &r, &rig, &p).unwrap().is_empty());
}

// ---------------------------------------------------------------------------------------
// The stereo pipeline on rendered masks
// ---------------------------------------------------------------------------------------

/// Skin mask of one camera: discs about the projected sphere centres with radius
/// `f r / z`; `hide` lists spheres left out of this view.
fn render(cam: &Camera, spheres: &[(Point3<f64>, f64)], hide: &[usize]) -> Vec<u8> {
    let discs: Vec<_> = spheres
        .iter()
        .enumerate()
        .filter(|(i, _)| !hide.contains(i))
        .map(|(_, (p, r))| {
            let c = cam.project(p).unwrap();
            let z = cam.camera_from_world(p).unwrap().z;
            (c.x, c.y, cam.intrinsics().focal().0 * r / z)
        })
        .collect();
    disc_mask(cam.width() as usize, cam.height() as usize, &discs)
}

/// Head still, hands moving apart and up at constant velocity (m/frame), and a small
/// skin-coloured distractor far behind, above the head (sphere 3).
fn scene(t: usize) -> Vec<(Point3<f64>, f64)> {
    let t = t as f64;
    vec![
        (Point3::new(0.15 + 0.006 * t, 0.12 - 0.004 * t, 1.3), 0.05),
        (Point3::new(-0.2 - 0.006 * t, 0.15 - 0.003 * t, 1.4), 0.05),
        (Point3::new(0.0, -0.3, 1.5), 0.09),
        (Point3::new(0.3, -1.1, 3.5), 0.06),
    ]
}

fn run_pipeline(params: StereoBlobParams) -> Vec<[Option<Point3<f64>>; 3]> {
    let rig = rectified_rig();
    let mut st = StereoBlobTracker::new(rig.clone(), params).unwrap();
    (0..25)
        .map(|t| {
            let s = scene(t);
            // The left hand is hidden from the right camera in frames 10..13.
            let hide_right: &[usize] = if (10..13).contains(&t) { &[0] } else { &[] };
            let l = render(rig.left(), &s, &[]);
            let r = render(rig.right(), &s, hide_right);
            st.update_masks(&l, &r, 320, 240).unwrap()
        })
        .collect()
}

#[test]
fn the_stereo_pipeline_gives_hands_and_head_in_3d() {
    let out = run_pipeline(StereoBlobParams::default());
    for (t, c) in out.iter().enumerate() {
        let truth = scene(t);
        for part in BodyPart::ALL {
            let i = part.index();
            let p = c[i].unwrap_or_else(|| panic!("frame {t}: {part:?} missing"));
            let e = (p - truth[i].0).norm();
            // Rasterised disc centroids are off by up to ~0.1 px in each view; 0.2 px
            // of disparity is ≈ 12 mm in depth at 1.4 m (z² / (f b) = 0.059 m/px). The
            // occluded hand is on its predicted path in the right view. Measured: at
            // most 14.4 mm; a swapped or wrong part would be ≥ 0.3 m off.
            assert!(e < 0.02, "frame {t}: {part:?} {e} m from the truth");
        }
    }
}

#[test]
fn without_predicted_tracks_an_occluded_hand_is_none() {
    let out = run_pipeline(StereoBlobParams {
        use_predicted: false,
        ..StereoBlobParams::default()
    });
    for (t, c) in out.iter().enumerate() {
        let occluded = (10..13).contains(&t);
        assert_eq!(c[0].is_none(), occluded, "frame {t}: left hand");
        assert!(c[1].is_some() && c[2].is_some(), "frame {t}");
    }
}

#[test]
fn identities_are_kept_by_track_ids() {
    let rig = rectified_rig();
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    let mut first = None;
    for t in 0..15 {
        let s = scene(t);
        st.update_masks(
            &render(rig.left(), &s, &[]),
            &render(rig.right(), &s, &[]),
            320,
            240,
        )
        .unwrap();
        let ids = st.part_track_ids();
        assert!(ids.iter().all(Option::is_some), "frame {t}");
        assert_eq!(*first.get_or_insert(ids), ids, "frame {t}");
        // The distractor is matched in stereo but is none of the parts.
        assert_eq!(st.pairs().len(), 4, "frame {t}");
    }
}

#[test]
fn bad_pipeline_input_is_rejected() {
    let rig = rectified_rig();
    let bad = StereoBlobParams {
        reacquire_gate_m: -1.0,
        ..StereoBlobParams::default()
    };
    assert!(matches!(
        StereoBlobTracker::new(rig.clone(), bad).unwrap_err(),
        Error::InvalidParameter { .. }
    ));
    let mut st = StereoBlobTracker::new(rig, StereoBlobParams::default()).unwrap();
    let m = vec![0u8; 160 * 120];
    let err = st.update_masks(&m, &m, 160, 120).unwrap_err();
    assert!(
        matches!(
            err,
            Error::ImageSizeMismatch {
                expected: (320, 240),
                got: (160, 120),
                ..
            }
        ),
        "{err}"
    );
    let err = st.update_masks(&m, &m, 320, 240).unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { .. }), "{err}");
    assert_eq!(st.positions(), [None; 3]);
}

#[test]
fn a_skin_coloured_object_out_of_reach_is_not_taken_for_a_hand() {
    use mocap_pf::blobs::{assign_head_and_hands_3d, BlobObservation};
    use nalgebra::{Point2, Point3};
    let obs = |x: f64, y: f64, area: f64| BlobObservation {
        centroid: Point2::new(x, y),
        area,
        width: area.sqrt(),
        height: area.sqrt(),
    };
    // Head (600 px) at 2.3 m, hands (250, 220 px) beside the body, and a large
    // skin-coloured box (900 px) on a shelf 4 m away: by area alone the box would win.
    let cands = [
        obs(160.0, 60.0, 600.0),
        obs(120.0, 150.0, 250.0),
        obs(205.0, 150.0, 220.0),
        obs(280.0, 80.0, 900.0),
    ];
    let points = [
        Point3::new(2.3, 0.0, 1.65),
        Point3::new(2.3, -0.3, 1.0),
        Point3::new(2.3, 0.3, 1.0),
        Point3::new(4.0, 1.2, 1.5),
    ];
    // Left hand = the one on the image's right (x = 205).
    assert_eq!(
        assign_head_and_hands_3d(&cands, &points, 1.0),
        Some([2, 1, 0])
    );
    // With the reach gate removed, the box would be taken for the head (largest area).
    assert_ne!(
        assign_head_and_hands_3d(&cands, &points, 10.0),
        Some([2, 1, 0])
    );
    // Too few candidates, or mismatched lengths: no assignment.
    assert_eq!(
        assign_head_and_hands_3d(&cands[..2], &points[..2], 1.0),
        None
    );
    assert_eq!(assign_head_and_hands_3d(&cands, &points[..3], 1.0), None);
}
