#![allow(clippy::unwrap_used)]
//! Skin blobs (paper §III-C, §IV): connected components, per-camera tracking through an
//! occlusion and a merge, stereo matching with distractors, triangulation, identity of
//! head and hands, and the stereo pipeline on rendered masks. All inputs are scripted;
//! nothing is random.

use approx::assert_relative_eq;
use mocap_pf::blobs::{
    assign_head_and_hands, assign_head_and_hands_with, match_stereo, silhouette_disparity,
    triangulate, Blob, BlobExtractor, BlobObservation, BlobParams, BlobTracker, BodyPart,
    PersonPrior, StereoBlobParams, StereoBlobTracker, StereoMatchParams, TrackState, TrackerParams,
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

// ---------------------------------------------------------------------------------------
// Silhouette disparity
// ---------------------------------------------------------------------------------------

/// The one blob of `mask` (320 × 240): labels, label, box, centroid.
fn one_blob(
    ex: &mut BlobExtractor,
    mask: &[u8],
) -> (Vec<u32>, u32, (usize, usize, usize, usize), f64) {
    let blobs = ex.extract(mask, 320, 240, &BlobParams::default()).unwrap();
    assert_eq!(blobs.len(), 1);
    let (bbox, cx) = (blobs[0].bbox, blobs[0].centroid.x);
    (ex.labels().to_vec(), 1, bbox, cx)
}

#[test]
fn silhouette_disparity_recovers_sub_pixel_shifts_of_a_disc() {
    let mut ex = BlobExtractor::new();
    for d in [7.0, 7.25, 7.4, 7.5, 7.8, 12.6] {
        let (l, ll, lb, _) = one_blob(&mut ex, &disc_mask(320, 240, &[(60.3, 40.2, 9.0)]));
        let (r, rl, rb, _) = one_blob(&mut ex, &disc_mask(320, 240, &[(60.3 - d, 40.2, 9.0)]));
        // Started 1.6 px off, as a centroid of the earlier kind might be.
        let got = silhouette_disparity(&l, ll, lb, &r, rl, rb, 320, 240, d - 1.6, 3)
            .unwrap()
            .unwrap();
        // A rasterised disc's symmetric difference is V-shaped only up to its
        // staircase edge; measured: at most 0.06 px off.
        assert!((got - d).abs() < 0.15, "shift {d}: got {got}");
    }
}

#[test]
fn silhouette_disparity_outside_the_search_range_is_none() {
    let mut ex = BlobExtractor::new();
    let (l, ll, lb, _) = one_blob(&mut ex, &disc_mask(320, 240, &[(60.0, 40.0, 9.0)]));
    let (r, rl, rb, _) = one_blob(&mut ex, &disc_mask(320, 240, &[(50.0, 40.0, 9.0)]));
    let at = |around: f64, radius: usize| {
        silhouette_disparity(&l, ll, lb, &r, rl, rb, 320, 240, around, radius).unwrap()
    };
    assert_eq!(at(10.0, 2), Some(10.0));
    // Shifts 6..=8, 4..=8 and 12..=16: the best of each is its end nearest 10.
    assert_eq!(at(6.5, 1), None);
    assert_eq!(at(6.0, 2), None);
    assert_eq!(at(14.0, 2), None);
    // Radius 0: one shift, no neighbours.
    assert_eq!(at(10.0, 0), None);
}

/// A silhouette narrower than the other in every row fits anywhere inside it: a
/// 10 px wide square (columns 50–59) against a 6 px wide bar (42–47) agrees equally
/// well at shifts 8–12, whose middle is the disparity of their centres (54.5 − 44.5).
#[test]
fn a_silhouette_inside_a_wider_one_gives_the_middle_of_the_tie() {
    let mut ex = BlobExtractor::new();
    let (l, ll, lb, _) = one_blob(&mut ex, &rect_mask(50, 30, 59, 39));
    let (r, rl, rb, _) = one_blob(&mut ex, &rect_mask(42, 30, 47, 39));
    let at = |radius: usize| {
        silhouette_disparity(&l, ll, lb, &r, rl, rb, 320, 240, 10.0, radius).unwrap()
    };
    assert_eq!(at(3), Some(10.0));
    // Shifts 8..=12: the tie runs into both ends.
    assert_eq!(at(2), None);
}

#[test]
fn bad_silhouette_disparity_input_is_rejected() {
    let mut ex = BlobExtractor::new();
    let (l, ll, lb, _) = one_blob(&mut ex, &disc_mask(320, 240, &[(60.0, 40.0, 9.0)]));
    let err = silhouette_disparity(&l[1..], ll, lb, &l, ll, lb, 320, 240, 0.0, 2).unwrap_err();
    assert!(
        matches!(err, Error::DimensionMismatch { got, .. } if got == 320 * 240 - 1),
        "{err}"
    );
    let err =
        silhouette_disparity(&l, ll, (10, 5, 320, 9), &l, ll, lb, 320, 240, 0.0, 2).unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "left_bbox",
                ..
            }
        ),
        "{err}"
    );
    let err =
        silhouette_disparity(&l, ll, lb, &l, ll, (10, 9, 12, 5), 320, 240, 0.0, 2).unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "right_bbox",
                ..
            }
        ),
        "{err}"
    );
    for bad in [f64::NAN, f64::INFINITY, 1e6] {
        let err = silhouette_disparity(&l, ll, lb, &l, ll, lb, 320, 240, bad, 2).unwrap_err();
        assert!(
            matches!(
                err,
                Error::InvalidParameter {
                    name: "around_px",
                    ..
                }
            ),
            "{err}"
        );
    }
    let err = silhouette_disparity(&l, ll, lb, &l, ll, lb, 320, 240, 0.0, 65).unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "radius_px",
                ..
            }
        ),
        "{err}"
    );
    let bad = StereoBlobParams {
        disparity_search_px: 65,
        ..StereoBlobParams::default()
    };
    let err = StereoBlobTracker::new(rectified_rig(), bad).unwrap_err();
    assert!(
        matches!(
            err,
            Error::InvalidParameter {
                name: "disparity_search_px",
                ..
            }
        ),
        "{err}"
    );
}

/// The still person's masks, with a strip of skin 2 px wide and 14 px tall seen by the
/// left camera only, against the right hand's disc on its left side (as a thumb or a
/// rim that one view sees and the other does not).
fn masks_with_a_strip_left_of_the_right_hand(rig: &StereoRig) -> (Vec<u8>, Vec<u8>) {
    let s = still_person();
    let mut l = render(rig.left(), &s, &[]);
    let (cx, cy, r) = discs_in(rig.left(), &s)[1];
    let x1 = (cx - r).ceil() as usize; // the disc's leftmost column
    for y in (cy - 7.0).round() as usize..(cy + 7.0).round() as usize {
        for x in x1 - 2..x1 {
            l[y * 320 + x] = 1;
        }
    }
    (l, render(rig.right(), &s, &[]))
}

#[test]
fn a_strip_seen_in_one_view_moves_the_centroids_depth_not_the_silhouettes() {
    let rig = rectified_rig();
    let truth = still_person()[1].0;
    let (l, r) = masks_with_a_strip_left_of_the_right_hand(&rig);
    let run = |search: usize| {
        let params = StereoBlobParams {
            disparity_search_px: search,
            ..StereoBlobParams::default()
        };
        let mut st = StereoBlobTracker::new(rig.clone(), params).unwrap();
        let mut p = None;
        for _ in 0..3 {
            p = st.update_masks(&l, &r, 320, 240).unwrap()[BodyPart::RightHand.index()];
        }
        let ids = st.part_track_ids()[BodyPart::RightHand.index()];
        let pair = st
            .pairs()
            .iter()
            .find(|q| Some((q.left_id, q.right_id)) == ids)
            .copied()
            .unwrap();
        (p.unwrap(), pair.silhouette_disparity)
    };
    // The centroids (the paper's triangulation): the strip (28 px against the disc's
    // 360) pulls the left centroid about 0.9 px left, 0.059 m of depth per pixel at
    // 1.4 m. Measured: 5.5 cm off.
    let (centroids, none) = run(0);
    assert_eq!(none, None);
    let e0 = (centroids - truth).norm();
    assert!(e0 > 0.03, "centroids {e0} m off");
    // The silhouettes: the strip costs every shift alike except where the shifted
    // right disc covers part of it. Measured: 0.7 cm off.
    let (silhouettes, d) = run(3);
    let e = (silhouettes - truth).norm();
    assert!(d.is_some());
    assert!(
        e < 0.015 && e < 0.4 * e0,
        "silhouettes {e} m off, centroids {e0} m"
    );
}

/// The still person seen by `rig` for three frames, with the default settings.
fn tracking_the_still_person(rig: StereoRig) -> StereoBlobTracker {
    let s = still_person();
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    let mut st = StereoBlobTracker::new(rig, StereoBlobParams::default()).unwrap();
    for _ in 0..3 {
        st.update_masks(&l, &r, 320, 240).unwrap();
    }
    st
}

#[test]
fn without_a_rectified_rig_or_label_images_the_centroids_are_triangulated() {
    let st = tracking_the_still_person(verged_rig());
    assert!(!st.pairs().is_empty());
    assert!(st.pairs().iter().all(|p| p.silhouette_disparity.is_none()));
    // On the rectified rig every measured pair of the same person has one.
    let mut st = tracking_the_still_person(rectified_rig());
    assert!(!st.pairs().is_empty());
    assert!(st.pairs().iter().all(|p| p.silhouette_disparity.is_some()));
    // Blobs without their label images (the extractors' are of the last masks).
    let (bl, br) = (
        st.left_extractor().blobs().to_vec(),
        st.right_extractor().blobs().to_vec(),
    );
    st.update_blobs(&bl, &br).unwrap();
    assert!(!st.pairs().is_empty());
    assert!(st.pairs().iter().all(|p| p.silhouette_disparity.is_none()));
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

// ---------------------------------------------------------------------------------------
// Jump gate, release and re-acquisition
// ---------------------------------------------------------------------------------------

/// The person of `scene(0)` standing still, without the distractor: `[left hand, right
/// hand, head]`.
fn still_person() -> Vec<(Point3<f64>, f64)> {
    scene(0).into_iter().take(3).collect()
}

/// Discs `(cx, cy, r)` (px) of spheres in one camera, as [`render`] draws them.
fn discs_in(cam: &Camera, spheres: &[(Point3<f64>, f64)]) -> Vec<(f64, f64, f64)> {
    spheres
        .iter()
        .map(|(p, r)| {
            let c = cam.project(p).unwrap();
            let z = cam.camera_from_world(p).unwrap().z;
            (c.x, c.y, cam.intrinsics().focal().0 * r / z)
        })
        .collect()
}

/// Masks of the still person where the right view sees the left hand's disc (same pixel
/// radius) at the projection of `left_hand_seen_right` instead: the left view is
/// unchanged, so the pair triangulates on the left camera's ray through the hand at the
/// depth of `left_hand_seen_right` (when that point lies on the ray).
fn masks_with_right_hand_at(
    rig: &StereoRig,
    left_hand_seen_right: &Point3<f64>,
) -> (Vec<u8>, Vec<u8>) {
    let s = still_person();
    let l = render(rig.left(), &s, &[]);
    let mut discs = discs_in(rig.right(), &s);
    let c = rig.right().project(left_hand_seen_right).unwrap();
    discs[0] = (c.x, c.y, discs[0].2);
    (l, disc_mask(320, 240, &discs))
}

/// The point on the left camera's ray through `p` (left camera at the origin of the
/// rectified rig) at camera depth `z`.
fn along_ray_at_depth(p: &Point3<f64>, z: f64) -> Point3<f64> {
    Point3::from(p.coords * (z / p.z))
}

#[test]
fn a_tracked_hand_that_jumps_in_depth_gives_none_not_the_far_point() {
    let rig = rectified_rig();
    let s = still_person();
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    for _ in 0..5 {
        st.update_masks(&l, &r, 320, 240).unwrap();
    }
    let ids = st.part_track_ids();
    assert!(ids.iter().all(Option::is_some));
    let before = st.positions()[0].unwrap();
    assert!((before - s[0].0).norm() < 0.02);

    // The right view's hand blob shifts by f b (1/0.85 - 1/1.3) = 33 · 0.407 = 13.4 px:
    // the pair now triangulates at depth 0.85 m on the same left ray, 0.45 · 1.011 =
    // 0.455 m nearer (|p| / z = 1.3139 / 1.3 for the hand at (0.15, 0.12, 1.3)) — more
    // than max_jump_m = 0.35 m.
    let near = along_ray_at_depth(&s[0].0, 0.85);
    let (l, r_jump) = masks_with_right_hand_at(&rig, &near);
    let out = st.update_masks(&l, &r_jump, 320, 240).unwrap();
    assert_eq!(out[0], None, "the jumped hand is not reported");
    assert!(out[1].is_some() && out[2].is_some());
    // The pair with the hand's track ids is there and triangulates near the jumped
    // point, and that point would pass the person prior: the jump gate rejected it.
    let (l_id, r_id) = ids[0].unwrap();
    let pair = st
        .pairs()
        .iter()
        .find(|p| p.left_id == l_id && p.right_id == r_id)
        .expect("the hand's tracks still make a pair");
    assert!(
        (pair.point - near).norm() < 0.03,
        "{}",
        (pair.point - near).norm()
    );
    assert!((pair.point - before).norm() > 0.35 + 0.05);
    assert!(PersonPrior::default().hand_reach_ok(&pair.point, &out[2].unwrap(), Some(&rig)));
    assert_eq!(
        st.part_track_ids(),
        ids,
        "one frame does not release the part"
    );

    // Back in place: the same tracks give the hand again.
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    let p = out[0].expect("the hand is back");
    assert!((p - s[0].0).norm() < 0.02, "{}", (p - s[0].0).norm());
    assert_eq!(st.part_track_ids(), ids);
}

#[test]
fn a_part_that_fails_its_jump_gate_too_long_is_released_and_reacquired() {
    // A permissive person prior, so that only the jump gate rejects the far point.
    let params = StereoBlobParams {
        person: PersonPrior {
            max_reach_m: 5.0,
            max_hand_behind_head_m: f64::INFINITY,
            ..PersonPrior::default()
        },
        ..StereoBlobParams::default()
    };
    assert_eq!((params.max_jump_m, params.release_after_frames), (0.35, 4));
    let rig = rectified_rig();
    let s = still_person();
    let mut st = StereoBlobTracker::new(rig.clone(), params).unwrap();
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    for _ in 0..5 {
        st.update_masks(&l, &r, 320, 240).unwrap();
    }
    let ids = st.part_track_ids();
    assert!(ids.iter().all(Option::is_some));

    // The right view's hand blob moves by 33 (1/1.3 - 1/3) = 14.4 px (inside the
    // tracker's 25 px gate, so the same track follows it): the pair triangulates at
    // depth 3 m on the hand's left ray, 1.7 · 1.0107 = 1.72 m behind. The jump gate
    // after k frames without a position is 0.35 (1 + k) = 0.35, 0.7, 1.05, 1.4 m for
    // k = 0..3, all below 1.72 m; after the 4th such frame the part is released.
    let far = along_ray_at_depth(&s[0].0, 3.0);
    let (l, r_far) = masks_with_right_hand_at(&rig, &far);
    for k in 0..4 {
        let out = st.update_masks(&l, &r_far, 320, 240).unwrap();
        assert_eq!(out[0], None, "frame {k} of the jump");
        assert!(out[1].is_some() && out[2].is_some(), "frame {k}");
        let (l_id, r_id) = ids[0].unwrap();
        assert!(
            st.pairs()
                .iter()
                .any(|p| p.left_id == l_id && p.right_id == r_id && (p.point - far).norm() < 0.15),
            "frame {k}: the hand's own tracks triangulate at the far point"
        );
        let released = st.part_track_ids()[0].is_none();
        assert_eq!(released, k == 3, "frame {k}");
        assert_eq!(st.part_track_ids()[1..], ids[1..], "frame {k}");
    }
    // Back in place: the vacant part is re-acquired by the nearest pair to its last
    // position, which is its old pair of tracks.
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    let p = out[0].expect("re-acquired");
    assert!((p - s[0].0).norm() < 0.02, "{}", (p - s[0].0).norm());
    assert_eq!(st.part_track_ids(), ids);
}

#[test]
fn bad_jump_and_release_settings_are_rejected() {
    let rig = rectified_rig();
    for bad in [
        StereoBlobParams {
            max_jump_m: 0.0,
            ..StereoBlobParams::default()
        },
        StereoBlobParams {
            max_jump_m: f64::NAN,
            ..StereoBlobParams::default()
        },
        StereoBlobParams {
            release_after_frames: 0,
            ..StereoBlobParams::default()
        },
        StereoBlobParams {
            person: PersonPrior {
                max_reach_m: -1.0,
                ..PersonPrior::default()
            },
            ..StereoBlobParams::default()
        },
        StereoBlobParams {
            person: PersonPrior {
                min_hand_to_head_area: 0.5,
                max_hand_to_head_area: 0.4,
                ..PersonPrior::default()
            },
            ..StereoBlobParams::default()
        },
        StereoBlobParams {
            person: PersonPrior {
                head_height_m: Some((2.0, 1.0)),
                ..PersonPrior::default()
            },
            ..StereoBlobParams::default()
        },
    ] {
        assert!(matches!(
            StereoBlobTracker::new(rig.clone(), bad).unwrap_err(),
            Error::InvalidParameter { .. }
        ));
    }
}

// ---------------------------------------------------------------------------------------
// The person prior
// ---------------------------------------------------------------------------------------

#[test]
fn hand_reach_with_the_rig_rejects_a_hand_far_behind_the_head() {
    // The rectified rig: left camera at the origin looking along +z, f = 300 px,
    // b = 0.11 m. A head on the optical axis at range 2.4 m; the slack of one pixel of
    // disparity there is r² / (f b) = 5.76 / 33 = 0.174545 m (hand computation), so a
    // hand may be up to 0.5 + 0.1745 = 0.6745 m behind the head.
    let rig = rectified_rig();
    let prior = PersonPrior::default();
    assert_eq!(
        (prior.max_reach_m, prior.max_hand_behind_head_m),
        (1.05, 0.5)
    );
    let head = Point3::new(0.0, 0.0, 2.4);
    let behind = |dz: f64| Point3::new(0.0, 0.3, 2.4 + dz);
    // 0.9 m behind, 0.3 m below: |hand - head| = √(0.09 + 0.81) = 0.949 m < 1.05 m.
    let far_behind = behind(0.9);
    assert!((far_behind - head).norm() < prior.max_reach_m);
    assert!(!prior.hand_reach_ok(&far_behind, &head, Some(&rig)));
    assert!(prior.hand_reach_ok(&far_behind, &head, None));
    // Either side of the 0.6745 m bound.
    assert!(prior.hand_reach_ok(&behind(0.66), &head, Some(&rig)));
    assert!(!prior.hand_reach_ok(&behind(0.69), &head, Some(&rig)));
    // In front of the head is always fine; beyond the reach never.
    assert!(prior.hand_reach_ok(&behind(-0.6), &head, Some(&rig)));
    let lateral = Point3::new(1.1, 0.0, 2.4);
    assert!(!prior.hand_reach_ok(&lateral, &head, None));
    assert!(!prior.hand_reach_ok(&lateral, &head, Some(&rig)));
}

#[test]
fn hand_size_is_depth_corrected_with_the_camera_centre() {
    let prior = PersonPrior::default();
    assert_eq!(
        (prior.min_hand_to_head_area, prior.max_hand_to_head_area),
        (0.08, 0.5)
    );
    let centre = Point3::origin();
    let (head_area, head) = (1000.0, Point3::new(0.0, 0.0, 2.4));
    // A face-sized skin object (a poster) 2.4 m behind the person looks small: 300 px
    // is 0.3 of the head's area as seen, inside [0.08, 0.5]. At the head's range it
    // would cover 300 · (|p| / 2.4)² with |p| = √(0.25 + 0.04 + 23.04) = 4.8301 m:
    // 300 · 4.0502 = 1215 px, 1.215 of the head's area (hand computation) → rejected.
    let poster = Point3::new(0.5, -0.2, 4.8);
    assert!(prior.hand_size_ok(300.0, &poster, head_area, &head, None));
    assert!(!prior.hand_size_ok(300.0, &poster, head_area, &head, Some(&centre)));
    // A real hand a little in front of the head: |p| = √(0.09 + 0.09 + 4.84) = 2.2405
    // m, 250 · (2.2405 / 2.4)² = 217.9 px = 0.218 of the head's → accepted either way.
    let hand = Point3::new(0.3, 0.3, 2.2);
    assert!(prior.hand_size_ok(250.0, &hand, head_area, &head, None));
    assert!(prior.hand_size_ok(250.0, &hand, head_area, &head, Some(&centre)));
    // A speck beside it: 50 · 0.8715 = 43.6 px = 0.044 < 0.08 → rejected.
    assert!(!prior.hand_size_ok(50.0, &hand, head_area, &head, Some(&centre)));
    // A large blob at the head's range: 600 px = 0.6 > 0.5 → rejected.
    assert!(!prior.hand_size_ok(600.0, &head, head_area, &head, Some(&centre)));
}

/// 320 × 240 cameras, f = 300 px, at 1.4 m height 11 cm apart along the world y,
/// looking along the world +x (camera x = −world y, camera y = −world z): the world is
/// z up, so the head-height prior applies as it does in a room.
fn z_up_rig() -> StereoRig {
    let k = Intrinsics::new(300.0, 300.0, 160.0, 120.0).unwrap();
    let r = nalgebra::Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, //
        -1.0, 0.0, 0.0, //
        0.0, -1.0, 0.0,
    ));
    let cam = |y: f64| {
        Camera::new(
            k,
            320,
            240,
            Isometry3::from_parts(
                Translation3::new(0.0, y, 1.4),
                UnitQuaternion::from_rotation_matrix(&r),
            ),
        )
        .unwrap()
    };
    StereoRig::new(cam(0.055), cam(-0.055)).unwrap()
}

#[test]
fn the_person_triple_beats_a_distractor_behind_the_person_with_the_rig() {
    let rig = z_up_rig();
    let prior = PersonPrior::default();
    // The person 2.4 m in front (world x), the head at 1.65 m; their left hand on the
    // image's right. A skin-coloured object 0.9 m farther from the cameras than the
    // head that looks hand-sized (450 px, larger than either hand).
    let cands = [
        obs(160.0, 60.0, 1000.0), // 0: head
        obs(205.0, 150.0, 250.0), // 1: left hand
        obs(115.0, 150.0, 240.0), // 2: right hand
        obs(150.0, 80.0, 450.0),  // 3: the object
    ];
    let points = [
        Point3::new(2.4, 0.0, 1.65),
        Point3::new(2.2, -0.3, 1.1),
        Point3::new(2.3, 0.3, 1.15),
        Point3::new(3.3, 0.2, 1.5),
    ];
    // Without the rig: the object is within reach of the head (|d| = √(0.81 + 0.04 +
    // 0.0225) = 0.934 m < 1.05 m) and 450 / 1000 = 0.45 ≤ 0.5 of its area, so the
    // largest triple is head + object + left hand (1700 px > 1690 > 1490); the left
    // hand is right of the object in the image (205 > 150), so it stays "left".
    assert_eq!(
        assign_head_and_hands_with(&cands, &points, None, &prior),
        Some([1, 3, 0])
    );
    // With the rig (left camera centre C = (0, 0.055, 1.4)), by hand: |H - C| =
    // 2.41361 m, |O - C| = 3.30469 m, so the object's depth-corrected area is
    // 450 · (3.30469 / 2.41361)² = 450 · 1.8747 = 843.6 px > 500 px; and it is
    // (O - H) · (H - C) / |H - C| = 0.875 m behind the head, more than 0.5 +
    // 2.41361² / (300 · 0.11) = 0.6765 m. The person's triple is taken.
    assert_eq!(
        assign_head_and_hands_with(&cands, &points, Some(&rig), &prior),
        Some([1, 2, 0])
    );
    // The head must be within its height range: the same person 1 m lower (head at
    // 0.65 m) is no person.
    let low: Vec<_> = points.iter().map(|p| p - nalgebra::Vector3::z()).collect();
    assert_eq!(
        assign_head_and_hands_with(&cands[..3], &low[..3], Some(&rig), &prior),
        None
    );
    assert_eq!(
        assign_head_and_hands_with(&cands[..3], &points[..3], Some(&rig), &prior),
        Some([1, 2, 0])
    );
}

// ---------------------------------------------------------------------------------------
// The shirt check of acquisition
// ---------------------------------------------------------------------------------------

/// A 320 × 240 foreground mask that is 1 in the rectangle `[x0, x1] × [y0, y1]`.
fn rect_mask(x0: usize, y0: usize, x1: usize, y1: usize) -> Vec<u8> {
    let mut m = vec![0u8; 320 * 240];
    for y in y0..=y1 {
        for x in x0..=x1 {
            m[y * 320 + x] = 1;
        }
    }
    m
}

/// The still person's torso in the left image: the head (centre (160, 60), radius
/// 18 px) ends at y ≈ 78, the hands are at (194.6, 147.7) and (117.1, 152.1) with
/// radii 11.5 and 10.7 px; a shirt from the chin down over x = 95..225 covers the
/// window below the head and the rings around both hands.
fn shirt() -> Vec<u8> {
    rect_mask(95, 79, 225, 239)
}

#[test]
fn acquisition_with_a_foreground_mask_needs_a_shirt_next_to_the_blobs() {
    let rig = rectified_rig();
    let s = still_person();
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    let fresh = || StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();

    // With the shirt: all three parts, where they are.
    let mut st = fresh();
    let out = st
        .update_with_foreground(&l, &r, Some(&shirt()), 320, 240)
        .unwrap();
    for (i, c) in out.iter().enumerate() {
        let e = (c.expect("assigned") - s[i].0).norm();
        assert!(e < 0.02, "part {i}: {e} m");
    }
    // Once acquired, the parts are kept by their track ids, shirt or not.
    let empty = vec![0u8; 320 * 240];
    let out = st
        .update_with_foreground(&l, &r, Some(&empty), 320, 240)
        .unwrap();
    assert!(out.iter().all(Option::is_some));

    // The same skin blobs with an empty foreground mask: three stereo pairs, but no
    // blob has shirt pixels next to it, so nothing is assigned.
    let mut st = fresh();
    for _ in 0..3 {
        let out = st
            .update_with_foreground(&l, &r, Some(&empty), 320, 240)
            .unwrap();
        assert_eq!(out, [None; 3]);
        assert_eq!(st.pairs().len(), 3);
        assert_eq!(st.part_track_ids(), [None; 3]);
    }
    // Without a foreground mask there is no shirt check.
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert!(out.iter().all(Option::is_some));

    // A shirt around the hands but not below the head (it starts at y = 115, the
    // window below the head ends at y ≈ 101): no head, so no person.
    let mut st = fresh();
    let hands_only = rect_mask(95, 115, 225, 239);
    let out = st
        .update_with_foreground(&l, &r, Some(&hands_only), 320, 240)
        .unwrap();
    assert_eq!(out, [None; 3]);
    // A collar below the head only, no sleeves around the hands: no hands.
    let mut st = fresh();
    let collar = rect_mask(130, 79, 190, 110);
    let out = st
        .update_with_foreground(&l, &r, Some(&collar), 320, 240)
        .unwrap();
    assert_eq!(out, [None; 3]);
}

#[test]
fn a_foreground_mask_of_the_wrong_length_is_rejected_without_losing_tracks() {
    let rig = rectified_rig();
    let s = still_person();
    let (l, r) = (render(rig.left(), &s, &[]), render(rig.right(), &s, &[]));
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    for _ in 0..3 {
        st.update_with_foreground(&l, &r, Some(&shirt()), 320, 240)
            .unwrap();
    }
    let ids = st.part_track_ids();
    let positions = st.positions();
    let tracks = st.left_tracker().tracks().to_vec();
    assert!(ids.iter().all(Option::is_some));
    let short = vec![1u8; 320 * 240 - 1];
    let err = st
        .update_with_foreground(&l, &r, Some(&short), 320, 240)
        .unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { .. }), "{err}");
    assert_eq!(st.part_track_ids(), ids);
    assert_eq!(st.positions(), positions);
    assert_eq!(
        st.left_tracker().tracks(),
        &tracks[..],
        "trackers untouched"
    );
    // The next valid frame goes on with the same parts.
    let out = st
        .update_with_foreground(&l, &r, Some(&shirt()), 320, 240)
        .unwrap();
    assert!(out.iter().all(Option::is_some));
    assert_eq!(st.part_track_ids(), ids);
}

// ---------------------------------------------------------------------------------------
// Predicted and merged tracks in stereo
// ---------------------------------------------------------------------------------------

/// The moving `scene` with the left hand hidden from both cameras in `hidden`.
fn run_hidden_in_both(
    params: StereoBlobParams,
    hidden: std::ops::Range<usize>,
) -> Vec<[Option<Point3<f64>>; 3]> {
    let rig = rectified_rig();
    let mut st = StereoBlobTracker::new(rig.clone(), params).unwrap();
    (0..22)
        .map(|t| {
            let s = scene(t);
            let hide: &[usize] = if hidden.contains(&t) { &[0] } else { &[] };
            let l = render(rig.left(), &s, hide);
            let r = render(rig.right(), &s, hide);
            st.update_masks(&l, &r, 320, 240).unwrap()
        })
        .collect()
}

#[test]
fn a_hand_hidden_in_both_views_is_predicted_for_at_most_max_predicted_frames() {
    let params = StereoBlobParams::default();
    assert_eq!(params.max_predicted_frames, 3);
    // Hidden in frames 10..16: its tracks are predicted with 1..=6 frames missed
    // (the trackers keep them up to max_missed = 10).
    let out = run_hidden_in_both(params, 10..16);
    for (t, c) in out.iter().enumerate() {
        let expected_some = !(13..16).contains(&t);
        assert_eq!(c[0].is_some(), expected_some, "frame {t}: left hand");
        assert!(c[1].is_some() && c[2].is_some(), "frame {t}");
        if let Some(p) = c[0] {
            // Measured frames are within 2 cm (see the pipeline test); predicted ones
            // are on the left ray of the constant-velocity prediction at the last
            // range, and the hand moves 7 mm per frame.
            let e = (p - scene(t)[0].0).norm();
            assert!(e < 0.03, "frame {t}: {e} m");
        }
    }
    // With a longer allowance the prediction is used throughout the occlusion.
    let out = run_hidden_in_both(
        StereoBlobParams {
            max_predicted_frames: 6,
            ..StereoBlobParams::default()
        },
        10..16,
    );
    assert!(out.iter().all(|c| c.iter().all(Option::is_some)));
}

#[test]
fn a_merged_track_is_held_inside_the_merged_blobs_box() {
    // Disc A (r = 8 px) moves right at 4 px/frame onto the still disc B at (100, 60) and
    // stops at x = 88, overlapping it: from frame 11 (A at 84, touching B) they are one
    // blob. A's constant-velocity prediction would go on at 4 px/frame and leave the
    // merged blob's box (x ≤ 108 + 0.5 + margin) within a few frames.
    let a_x = |t: usize| (40.0 + 4.0 * t as f64).min(88.0);
    let params = TrackerParams::default();
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(params).unwrap();
    let mut ids = None;
    let mut merged_frames = 0;
    let mut held_frames = 0;
    let mut merge_start = None;
    for t in 0..25 {
        let blobs = blobs_of(&mut ex, &[(a_x(t), 60.0, 8.0), (100.0, 60.0, 8.0)]);
        tr.update(&blobs).unwrap();
        assert_eq!(tr.tracks().len(), 2, "frame {t}");
        let (id_a, id_b) = *ids.get_or_insert_with(|| {
            let t0 = &tr.tracks()[0];
            if (t0.position.x - 40.0).abs() < 1.0 {
                (t0.id, tr.tracks()[1].id)
            } else {
                (tr.tracks()[1].id, t0.id)
            }
        });
        if blobs.len() == 1 {
            merged_frames += 1;
            let start = *merge_start.get_or_insert(t);
            let b = &blobs[0];
            for id in [id_a, id_b] {
                let k = tr.track(id).unwrap();
                assert_eq!(k.state, TrackState::Merged, "frame {t}");
                assert!(
                    b.bbox_contains(&k.position, params.merge_margin_px),
                    "frame {t}: track {id} at {} outside {:?}",
                    k.position,
                    b.bbox
                );
            }
            let a = tr.track(id_a).unwrap();
            // Free constant-velocity prediction: A's position when the merge started
            // plus 4 px per frame since.
            let free = a_x(start - 1) + 4.0 * (t - start + 1) as f64;
            let edge = b.bbox.2 as f64 + 0.5 + params.merge_margin_px;
            if free > edge {
                held_frames += 1;
                assert_eq!(a.position.x, edge, "frame {t}: held at the box's edge");
                assert_eq!(a.velocity.x, 0.0, "frame {t}: stopped moving out");
            } else {
                // Still inside: the prediction itself, not the merged centroid.
                assert!(
                    (a.position.x - free).abs() < 1e-9,
                    "frame {t}: {}",
                    a.position
                );
            }
        } else {
            assert_eq!(tr.track(id_a).unwrap().state, TrackState::Measured);
        }
    }
    assert_eq!(merge_start, Some(11));
    assert!(merged_frames >= 10, "{merged_frames}");
    assert!(
        held_frames >= 5,
        "{held_frames} frames where the free prediction left the box"
    );
}

#[test]
fn during_a_merge_a_part_keeps_its_range_from_the_left_camera() {
    // The left hand, 0.2 m in front of the head, sweeps across the face at 2 cm per
    // frame and stops in front of it: hand and head blobs merge in both views from
    // frame 10, and the merged tracks follow their constant-velocity predictions.
    let rig = rectified_rig();
    let hand = |t: usize| Point3::new((0.34 - 0.02 * t as f64).max(0.04), -0.3, 1.3);
    let spheres = |t: usize| {
        vec![
            (hand(t), 0.05),
            (Point3::new(-0.25, 0.15, 1.4), 0.05),
            (Point3::new(0.0, -0.3, 1.5), 0.09),
        ]
    };
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    let origin = rig.left().centre();
    let mut last_range: [Option<f64>; 3] = [None; 3];
    let mut held = [0usize; 3];
    let mut largest_raw_offset: f64 = 0.0;
    for t in 0..22 {
        let s = spheres(t);
        let out = st
            .update_masks(
                &render(rig.left(), &s, &[]),
                &render(rig.right(), &s, &[]),
                320,
                240,
            )
            .unwrap();
        let ids = st.part_track_ids();
        for i in [0, 2] {
            let p = out[i].unwrap_or_else(|| panic!("frame {t}: part {i} missing"));
            let (l_id, r_id) = ids[i].unwrap();
            let pair = st
                .pairs()
                .iter()
                .find(|p| p.left_id == l_id && p.right_id == r_id)
                .unwrap();
            let range = (p - origin).norm();
            if pair.predicted {
                // Merged in at least one view: the part stays at its last range, on
                // the left ray through the pair's left centroid.
                let r0 = last_range[i].unwrap();
                assert!(
                    (range - r0).abs() < 1e-9,
                    "frame {t}: part {i} at {range} m, was {r0} m"
                );
                let (o, dir) = rig.left().ray(pair.left.centroid).unwrap();
                assert!(((p - o).normalize() - dir.into_inner()).norm() < 1e-9);
                held[i] += 1;
                largest_raw_offset =
                    largest_raw_offset.max(((pair.point - origin).norm() - r0).abs());
            } else {
                assert!(
                    (p - pair.point).norm() < 1e-12,
                    "frame {t}: measured pairs as triangulated"
                );
                if i == 0 {
                    assert!((p - hand(t)).norm() < 0.02, "frame {t}");
                }
            }
            last_range[i] = Some(range);
        }
    }
    assert!(held[0] >= 8 && held[2] >= 8, "held frames {held:?}");
    // The triangulation of the hand's predicted centroids wandered off by several cm
    // (measured: 5.9 cm), which the depth hold kept out.
    assert!(largest_raw_offset > 0.03, "{largest_raw_offset}");
}

// ---------------------------------------------------------------------------------------
// Merge rules: young tracks and dominated merges
// ---------------------------------------------------------------------------------------

/// Disc A (r = 7 px, 149 px) moving right at 4 px/frame along y = 60 from x = 20; in
/// frame 8 (A at x = 52) a small disc (r = 3 px, 29 px) appears once at (65, 60), just
/// ahead of A (A's pixels end at x = 59, the small disc's start at x = 62: two blobs),
/// and is gone from frame 9 on while A moves over where it was (A at x = 56, 60, 64,
/// 68: its box, grown by the 2 px margin, contains (65, 60) in each of these frames).
/// Per frame 9..13: A's state, A's distance (px) from its true centre, the state of the
/// one-detection track.
fn one_frame_speck_ahead_of_a_disc(params: TrackerParams) -> Vec<(TrackState, f64, TrackState)> {
    let a_x = |t: usize| 20.0 + 4.0 * t as f64;
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(params).unwrap();
    let mut out = Vec::new();
    let mut speck_id = None;
    for t in 0..13 {
        let mut discs = vec![(a_x(t), 60.0, 7.0)];
        if t == 8 {
            discs.push((65.0, 60.0, 3.0));
        }
        let blobs = blobs_of(&mut ex, &discs);
        assert_eq!(blobs.len(), discs.len(), "frame {t}: separate blobs");
        assert_eq!(blobs[0].area, 149);
        tr.update(&blobs).unwrap();
        // A's track is the oldest.
        let a = tr.tracks()[0].clone();
        if t == 8 {
            assert_eq!(tr.tracks().len(), 2);
            let speck = &tr.tracks()[1];
            assert_eq!((speck.hits, speck.area), (1, 29.0));
            speck_id = Some(speck.id);
        }
        if t >= 9 {
            let speck = tr.track(speck_id.unwrap()).unwrap();
            assert_eq!(speck.hits, 1, "frame {t}: no own measurement since");
            let err = (a.position - Point2::new(a_x(t), 60.0)).norm();
            out.push((a.state, err, speck.state));
        }
    }
    out
}

/// `merge_min_hits`: a track born of one detection that coasts into another track's
/// blob is not merged into it. With the default (3) the speck's track is predicted and
/// A is measured from its own blob: a disc about an integer centre has its centroid
/// exactly there, so the error is 0 (up to rounding). With 0 or 1 (the speck has 1
/// hit) the same scene is a merge: the speck's track is merged, and since 29 ≤ 0.25 ·
/// 149 the merge is dominated by A. The blob (149 px) is no larger than A alone, so the
/// speck is taken to be hidden, not subtracted: A is measured from the blob as it is,
/// again exactly (subtracting the speck's 29 px at its coasting prediction (65, 60)
/// would put A off by 29 (x − 65) / (149 − 29) = −2.18, −1.21, −0.24, +0.73 px at
/// x = 56, 60, 64, 68). With the dominance rule off too, A is merged (frozen on its
/// prediction), as before the rule.
#[test]
fn a_one_detection_track_does_not_join_a_blob_as_a_merge() {
    let default = TrackerParams::default();
    assert_eq!(default.merge_min_hits, 3);
    for min_hits in [2, 3] {
        let out = one_frame_speck_ahead_of_a_disc(TrackerParams {
            merge_min_hits: min_hits,
            ..default
        });
        for (k, &(a_state, a_err, speck_state)) in out.iter().enumerate() {
            let t = 9 + k;
            assert_eq!(
                a_state,
                TrackState::Measured,
                "min hits {min_hits}, frame {t}"
            );
            assert_eq!(
                speck_state,
                TrackState::Predicted,
                "min hits {min_hits}, frame {t}"
            );
            assert!(
                a_err < 1e-9,
                "min hits {min_hits}, frame {t}: A {a_err} px off"
            );
        }
    }
    for min_hits in [0, 1] {
        let params = TrackerParams {
            merge_min_hits: min_hits,
            ..default
        };
        let out = one_frame_speck_ahead_of_a_disc(params);
        assert_eq!(out.len(), 4);
        for (k, &(a_state, a_err, speck_state)) in out.iter().enumerate() {
            let t = 9 + k;
            assert_eq!(
                speck_state,
                TrackState::Merged,
                "min hits {min_hits}, frame {t}"
            );
            assert_eq!(
                a_state,
                TrackState::Measured,
                "min hits {min_hits}, frame {t}"
            );
            assert!(
                a_err < 1e-9,
                "min hits {min_hits}, frame {t}: A {a_err} px off"
            );
        }
        let out = one_frame_speck_ahead_of_a_disc(TrackerParams {
            merge_dominance: 0.0,
            ..params
        });
        for (k, &(a_state, _, speck_state)) in out.iter().enumerate() {
            let t = 9 + k;
            assert_eq!(
                (a_state, speck_state),
                (TrackState::Merged, TrackState::Merged),
                "min hits {min_hits}, no dominance, frame {t}"
            );
        }
    }
}

/// A large disc L (r = 12 px, 441 px) moving right at 2 px/frame along y = 60 from
/// x = 30 and stopping at x = 70, onto a still disc S of radius `r_small` at (80, 60)
/// tracked from frame 0. Per frame: the number of blobs, L's state and signed x error
/// (px) from its true centre, S's state.
fn large_disc_onto_a_small_one(
    r_small: f64,
    params: TrackerParams,
) -> Vec<(usize, TrackState, f64, TrackState)> {
    let l_x = |t: usize| (30.0 + 2.0 * t as f64).min(70.0);
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(params).unwrap();
    (0..30)
        .map(|t| {
            let blobs = blobs_of(&mut ex, &[(l_x(t), 60.0, 12.0), (80.0, 60.0, r_small)]);
            tr.update(&blobs).unwrap();
            assert_eq!(tr.tracks().len(), 2, "frame {t}");
            // Equal areas keep creation order: L's blob is the larger, so L's track is
            // the first.
            let (l, s) = (&tr.tracks()[0], &tr.tracks()[1]);
            assert!(l.area > s.area, "frame {t}");
            assert!((s.position - Point2::new(80.0, 60.0)).norm() < 1e-9);
            (blobs.len(), l.state, l.position.x - l_x(t), s.state)
        })
        .collect()
}

/// `merge_dominance`: a large disc touching and then covering most of a small still
/// disc (29 px ≤ 0.25 · 441 px: a head touching a small skin-coloured patch) stays
/// measured, from the merged blob's moments minus the small track's (29 px at its
/// prediction, its exact centre (80, 60) since it does not move). In the first merged
/// frame the discs only touch (L at x = 64: its pixels end at x = 76, S's start at 77),
/// so the subtraction is exact. Later they overlap by `o` pixels (centroid `c_o`,
/// within L's disc): L's measured centroid is then L minus the overlap, off by `o |c_L
/// − c_o| / (441 − o) ≤ 29 · 12 / 412 = 0.84 px` (hand computation; measured: 0.55
/// px once L stops), hence the 1 px tolerance — whereas a merged L coasts on its
/// prediction, 2 px/frame past where it stopped. With `merge_dominance: 0` L is merged
/// instead. A disc of r = 7 px (149 px, 0.34 of L's area: a hand in front of the face)
/// is no dominated merge: both tracks are merged, as for the equal discs of
/// `crossing_discs_merge_without_swapping_ids`.
#[test]
fn a_large_track_dominating_a_merge_is_measured_without_the_small_one() {
    let default = TrackerParams::default();
    assert_eq!(default.merge_dominance, 0.25);
    let out = large_disc_onto_a_small_one(3.0, default);
    let first_merged = out.iter().position(|o| o.0 == 1).unwrap();
    assert_eq!(first_merged, 17, "L at x = 64 touches S");
    assert!(out[first_merged].2.abs() < 1e-9, "{}", out[first_merged].2);
    for (t, &(n_blobs, l_state, l_err, s_state)) in out.iter().enumerate() {
        if t < first_merged {
            assert_eq!(n_blobs, 2, "frame {t}");
            assert_eq!(
                (l_state, s_state),
                (TrackState::Measured, TrackState::Measured)
            );
        } else {
            assert_eq!(n_blobs, 1, "frame {t}");
            assert_eq!(l_state, TrackState::Measured, "frame {t}");
            assert_eq!(s_state, TrackState::Merged, "frame {t}");
            assert!(l_err.abs() < 1.0, "frame {t}: L {l_err} px off");
        }
    }
    // The overlap pulls L's centroid away from S, by a fraction of a pixel.
    assert!(out[29].2 < -0.1, "{}", out[29].2);

    // Without the rule: L is merged and coasts past where it stopped.
    let off = large_disc_onto_a_small_one(
        3.0,
        TrackerParams {
            merge_dominance: 0.0,
            ..default
        },
    );
    for (t, &(n_blobs, l_state, _, s_state)) in off.iter().enumerate() {
        let merged = n_blobs == 1;
        assert_eq!(merged, t >= first_merged, "frame {t}");
        let expected = if merged {
            TrackState::Merged
        } else {
            TrackState::Measured
        };
        assert_eq!((l_state, s_state), (expected, expected), "frame {t}");
    }
    assert!(off[29].2 > 5.0, "{}", off[29].2);

    // A hand-sized partner (0.34 of L's area > 0.25): an ordinary merge.
    let hand = large_disc_onto_a_small_one(7.0, default);
    let merged: Vec<_> = hand.iter().filter(|o| o.0 == 1).collect();
    assert!(merged.len() >= 10, "{} merged frames", merged.len());
    for o in merged {
        assert_eq!((o.1, o.3), (TrackState::Merged, TrackState::Merged));
    }
}

/// A hand that grows over a small still patch is measured again (the scene-15 case of
/// the oac-demo pointing scenes: the right hand comes over a skin-coloured patch of the
/// background, then turns and shows more skin). A disc H of r = 5 px moves right at 2
/// px/frame along y = 60 from x = 40 and stops at x = 80, on a still disc S at (80, 60)
/// tracked from frame 0 whose area is just over a quarter of H's: the merge is no
/// dominated one, both tracks are merged. From frame 25 H grows by 0.25 px/frame to r
/// = 9 px and hides S: once the blob minus S is more than four times S
/// (`merge_dominance` 0.25 of H's grown area), H is measured again, from the whole
/// blob (its pixels are exactly H's disc, so its centroid is H's centre) — where with
/// the area H had before the merge the merge would stay forever (the blob keeps
/// exceeding (1 + 0.35) times it, the sticky-merge test).
#[test]
fn a_hand_growing_over_a_small_patch_is_measured_again() {
    let h_x = |t: usize| (40.0 + 2.0 * t as f64).min(80.0);
    let h_r = |t: usize| (5.0 + 0.25 * t.saturating_sub(25) as f64).min(9.0);
    let s_r = 2.9;
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let mut states = Vec::new();
    for t in 0..50 {
        let blobs = blobs_of(&mut ex, &[(h_x(t), 60.0, h_r(t)), (80.0, 60.0, s_r)]);
        tr.update(&blobs).unwrap();
        assert_eq!(tr.tracks().len(), 2, "frame {t}");
        let (h, s) = (&tr.tracks()[0], &tr.tracks()[1]);
        if t == 5 {
            let ratio = s.area / h.area;
            assert!(ratio > 0.25 && ratio < 0.35, "S/H areas {ratio}");
        }
        states.push((
            blobs.len(),
            h.state,
            (h.position - Point2::new(h_x(t), 60.0)).norm(),
            s.state,
        ));
    }
    let first_merged = states.iter().position(|o| o.0 == 1).unwrap();
    assert!(first_merged < 20, "merged from frame {first_merged}");
    // An ordinary merge while H keeps its size...
    for (t, o) in states.iter().enumerate().take(25).skip(first_merged) {
        assert_eq!(
            (o.1, o.3),
            (TrackState::Merged, TrackState::Merged),
            "frame {t}"
        );
    }
    // ...and H measured again once it has grown, exactly at its centre.
    let back = states
        .iter()
        .position(|o| o.1 == TrackState::Measured && o.0 == 1)
        .unwrap();
    assert!((25..40).contains(&back), "measured again at frame {back}");
    for (t, o) in states.iter().enumerate().skip(back) {
        assert_eq!(
            (o.1, o.3),
            (TrackState::Measured, TrackState::Merged),
            "frame {t}"
        );
        assert!(o.2 < 1e-9, "frame {t}: H {} px off", o.2);
    }
}

/// The growth rule is for still partners only: a hand (r = 7 px, 0.34 of the head's
/// area) that moves at 2 px/frame across a still head (r = 12 px at (80, 60)) and grows
/// meanwhile to r = 16 px (coming towards the cameras) makes the blob grow, not the
/// head. Both stay merged; with the rule applied to moving partners too, the head would
/// be "measured" at the blob's centroid, which the grown hand dominates, from the
/// frame where the blob leaves four times the hand's area to the head.
#[test]
fn a_moving_partner_that_grows_keeps_the_merge() {
    let hand_x = |t: usize| 40.0 + 2.0 * t as f64;
    let hand_r = |t: usize| (7.0 + 0.5 * t.saturating_sub(12) as f64).min(16.0);
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let (mut merged_frames, mut largest_blob) = (0, 0);
    for t in 0..32 {
        let blobs = blobs_of(&mut ex, &[(80.0, 60.0, 12.0), (hand_x(t), 60.0, hand_r(t))]);
        tr.update(&blobs).unwrap();
        assert_eq!(tr.tracks().len(), 2, "frame {t}");
        if blobs.len() == 1 {
            merged_frames += 1;
            largest_blob = largest_blob.max(blobs[0].area);
            let states: Vec<_> = tr.tracks().iter().map(|k| k.state).collect();
            assert_eq!(states, [TrackState::Merged; 2], "frame {t}");
        }
    }
    assert!(merged_frames >= 15, "{merged_frames} merged frames");
    // The blob grew beyond the head plus four hands before the merge.
    assert!(
        largest_blob > 441 + 4 * 149,
        "largest blob {largest_blob} px"
    );
}

// ---------------------------------------------------------------------------------------
// Expected positions (the filter's feedback)
// ---------------------------------------------------------------------------------------

/// Masks of the still person with the right hand hidden from both cameras: only the
/// head and the left hand are seen, so no triple of blobs is a person.
fn head_and_left_hand_masks(rig: &StereoRig) -> (Vec<u8>, Vec<u8>) {
    let s = still_person();
    (render(rig.left(), &s, &[1]), render(rig.right(), &s, &[1]))
}

/// The stereo pairs' points of the head and the left hand in [`head_and_left_hand_masks`]
/// (`[left hand, head]`), nearest to the true centres (within 2 cm; see
/// `the_stereo_pipeline_gives_hands_and_head_in_3d`).
fn seen_points(st: &StereoBlobTracker) -> [Point3<f64>; 2] {
    let s = still_person();
    [s[0].0, s[2].0].map(|truth| {
        let p = st
            .pairs()
            .iter()
            .map(|p| p.point)
            .min_by(|a, b| (a - truth).norm().total_cmp(&(b - truth).norm()))
            .unwrap();
        assert!((p - truth).norm() < 0.02, "{}", (p - truth).norm());
        p
    })
}

/// Offsets of expected positions from the truth (m): 0.1375 m for the hand and the
/// head, inside `expected_gate_m` = 0.2 m plus the blobs' triangulation error (< 2 cm).
fn near_offset() -> nalgebra::Vector3<f64> {
    nalgebra::Vector3::new(0.08, 0.05, -0.1)
}

/// With every part vacant and only the head and one hand in view there is no
/// admissible triple, so without expected positions nothing is acquired, frame after
/// frame (both blobs are stereo pairs: it is the identity that fails). With the
/// expected positions of the head and that hand (0.1375 m off, inside the 0.2 m gate)
/// both are acquired at once, and the hand takes the role of the expectation that
/// reached it — the left hand's if given as `c_1`, the right hand's if given as `c_2` —
/// and keeps it (by its track ids) in the next frames without expectations. The same
/// holds after the person was tracked and then lost (every track deleted): the
/// expectation decides, not the part's last position.
#[test]
fn with_every_part_lost_expected_positions_reacquire_the_head_and_one_hand() {
    let rig = rectified_rig();
    let s = still_person();
    let (l, r) = head_and_left_hand_masks(&rig);
    let (hand, head) = (s[0].0, s[2].0);
    let e = near_offset();
    for role in [0, 1] {
        let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
        for t in 0..3 {
            let out = st.update_masks(&l, &r, 320, 240).unwrap();
            assert_eq!(out, [None; 3], "role {role}, frame {t}");
            assert_eq!(st.pairs().len(), 2);
            assert_eq!(st.part_track_ids(), [None; 3]);
        }
        let mut expected = [None; 3];
        expected[role] = Some(hand + e);
        expected[2] = Some(head - e);
        st.set_expected(expected).unwrap();
        for t in 0..3 {
            let out = st.update_masks(&l, &r, 320, 240).unwrap();
            let p_hand = out[role].unwrap_or_else(|| panic!("role {role}, frame {t}"));
            assert!((p_hand - hand).norm() < 0.02, "role {role}, frame {t}");
            assert!(
                (out[2].unwrap() - head).norm() < 0.02,
                "role {role}, frame {t}"
            );
            assert_eq!(
                out[1 - role],
                None,
                "role {role}, frame {t}: the hidden hand"
            );
        }
    }

    // Tracked as the left hand, then out of view until every track is deleted
    // (max_missed = 10), then back: nothing without expectations; with the hand
    // expected as the right hand, it is the right hand.
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    st.set_expected([Some(hand + e), None, Some(head - e)])
        .unwrap();
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert!(out[0].is_some() && out[2].is_some());
    let empty = vec![0u8; 320 * 240];
    for _ in 0..12 {
        st.update_masks(&empty, &empty, 320, 240).unwrap();
    }
    assert!(st.left_tracker().tracks().is_empty());
    assert_eq!(st.part_track_ids(), [None; 3]);
    for t in 0..3 {
        let out = st.update_masks(&l, &r, 320, 240).unwrap();
        assert_eq!(out, [None; 3], "back, frame {t}");
    }
    st.set_expected([None, Some(hand + e), Some(head - e)])
        .unwrap();
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert_eq!(out[0], None);
    assert!((out[1].unwrap() - hand).norm() < 0.02);
    assert!((out[2].unwrap() - head).norm() < 0.02);
}

/// The expectation gate `expected_gate_m` (0.2 m), from the pairs' triangulated
/// points: expected positions 0.19 m from them acquire the head and the hand, 0.21 m
/// acquire nothing (no other blob is nearer: the offsets point away from the other
/// part, and the two are 0.47 m apart). With the head expected right and the hand
/// 0.21 m off, only the head is acquired.
#[test]
fn an_expected_position_beyond_its_gate_acquires_nothing() {
    let rig = rectified_rig();
    let params = StereoBlobParams::default();
    assert_eq!(params.expected_gate_m, 0.2);
    let (l, r) = head_and_left_hand_masks(&rig);
    // Away from the head for the hand (+x), away from the hand for the head (−y: up).
    let (away_hand, away_head) = (nalgebra::Vector3::x(), -nalgebra::Vector3::y());
    let run = |d_hand: f64, d_head: f64| {
        let mut st = StereoBlobTracker::new(rig.clone(), params).unwrap();
        assert_eq!(st.update_masks(&l, &r, 320, 240).unwrap(), [None; 3]);
        let [hand, head] = seen_points(&st);
        st.set_expected([
            Some(hand + away_hand * d_hand),
            None,
            Some(head + away_head * d_head),
        ])
        .unwrap();
        st.update_masks(&l, &r, 320, 240)
            .unwrap()
            .map(|p| p.is_some())
    };
    assert_eq!(run(0.19, 0.19), [true, false, true]);
    assert_eq!(run(0.21, 0.21), [false, false, false]);
    assert_eq!(run(0.21, 0.0), [false, false, true]);
    assert_eq!(run(0.0, 0.21), [true, false, false]);
}

/// `set_expected` rejects a non-finite coordinate with [`Error::NonFinite`] naming the
/// part, and changes nothing: expectations set before survive a rejected call (the
/// next update acquires with them), and the finite parts of a rejected call are not
/// taken either (the left hand expected alone is acquired, as a control, but not when
/// its expectation came with a rejected head).
#[test]
fn set_expected_rejects_non_finite_positions_and_changes_nothing() {
    let rig = rectified_rig();
    let s = still_person();
    let (l, r) = head_and_left_hand_masks(&rig);
    let e = near_offset();
    let good = [Some(s[0].0 + e), None, Some(s[2].0 - e)];
    let fresh = || StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();

    let mut st = fresh();
    st.set_expected(good).unwrap();
    for (bad, index) in [
        ([Some(Point3::new(f64::NAN, 0.0, 1.3)), None, None], 0),
        ([None, Some(Point3::new(0.0, f64::INFINITY, 1.3)), None], 1),
        (
            [None, None, Some(Point3::new(0.0, 0.0, f64::NEG_INFINITY))],
            2,
        ),
    ] {
        let err = st.set_expected(bad).unwrap_err();
        let Error::NonFinite {
            index: i, value, ..
        } = err
        else {
            panic!("{err}");
        };
        assert_eq!(i, index);
        assert!(!value.is_finite());
    }
    assert_eq!(st.positions(), [None; 3]);
    assert_eq!(st.part_track_ids(), [None; 3]);
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert!(
        out[0].is_some() && out[2].is_some(),
        "the earlier expectation: {out:?}"
    );

    let mut st = fresh();
    let err = st
        .set_expected([good[0], None, Some(Point3::new(0.0, f64::NAN, 1.5))])
        .unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 2, .. }), "{err}");
    assert_eq!(st.update_masks(&l, &r, 320, 240).unwrap(), [None; 3]);
    // Had the finite part been kept, the hand would have been acquired alone.
    let mut st = fresh();
    st.set_expected([good[0], None, None]).unwrap();
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert!(out[0].is_some() && out[2].is_none(), "{out:?}");
}

/// Expected positions are used by the next update only: given before a frame in which
/// nothing is in view, they are gone by the frame after it, in which the head and the
/// hand are back (nothing acquired, as without expectations); given again, they
/// acquire.
#[test]
fn an_expected_position_is_used_by_the_next_update_only() {
    let rig = rectified_rig();
    let s = still_person();
    let (l, r) = head_and_left_hand_masks(&rig);
    let e = near_offset();
    let good = [Some(s[0].0 + e), None, Some(s[2].0 - e)];
    let empty = vec![0u8; 320 * 240];
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    st.set_expected(good).unwrap();
    assert_eq!(
        st.update_masks(&empty, &empty, 320, 240).unwrap(),
        [None; 3]
    );
    assert_eq!(st.update_masks(&l, &r, 320, 240).unwrap(), [None; 3]);
    assert_eq!(st.pairs().len(), 2);
    assert_eq!(st.update_masks(&l, &r, 320, 240).unwrap(), [None; 3]);
    st.set_expected(good).unwrap();
    let out = st.update_masks(&l, &r, 320, 240).unwrap();
    assert!(out[0].is_some() && out[2].is_some(), "{out:?}");
}

/// As in `during_a_merge_a_part_keeps_its_range_from_the_left_camera`, with the left
/// hand's expected position given before every even frame, 6 cm behind the true hand
/// in frames 0, 4, 8, … and 6 cm in front of it in frames 2, 6, 10, … (ranges about
/// 5.8 cm beyond and short of the true one, so away from the last held range). A
/// merged (predicted) pair then puts the hand on the left ray through its left centroid
/// at the expected position's range (to 1e-9 m); in the odd frames, without an
/// expectation, at the last range, which is the previous frame's expected one; a
/// measured pair is the triangulated point whether or not an expectation was given. The
/// head, never given one, keeps its last range throughout.
#[test]
fn during_a_merge_a_part_takes_its_range_from_the_expected_position() {
    let rig = rectified_rig();
    let hand = |t: usize| Point3::new((0.34 - 0.02 * t as f64).max(0.04), -0.3, 1.3);
    let shift = |t: usize| {
        let dz = if t.is_multiple_of(4) { 0.06 } else { -0.06 };
        nalgebra::Vector3::new(0.0, 0.0, dz)
    };
    let spheres = |t: usize| {
        vec![
            (hand(t), 0.05),
            (Point3::new(-0.25, 0.15, 1.4), 0.05),
            (Point3::new(0.0, -0.3, 1.5), 0.09),
        ]
    };
    let mut st = StereoBlobTracker::new(rig.clone(), StereoBlobParams::default()).unwrap();
    let origin = rig.left().centre();
    let mut last_range: [Option<f64>; 3] = [None; 3];
    let mut held_at_expected = 0;
    let mut held_at_last = [0usize; 3];
    for t in 0..22usize {
        let expected = t.is_multiple_of(2).then(|| hand(t) + shift(t));
        if let Some(e) = expected {
            st.set_expected([Some(e), None, None]).unwrap();
        }
        let s = spheres(t);
        let out = st
            .update_masks(
                &render(rig.left(), &s, &[]),
                &render(rig.right(), &s, &[]),
                320,
                240,
            )
            .unwrap();
        let ids = st.part_track_ids();
        for i in [0, 2] {
            let p = out[i].unwrap_or_else(|| panic!("frame {t}: part {i} missing"));
            let (l_id, r_id) = ids[i].unwrap();
            let pair = st
                .pairs()
                .iter()
                .find(|p| p.left_id == l_id && p.right_id == r_id)
                .unwrap();
            let range = (p - origin).norm();
            if pair.predicted {
                let (o, dir) = rig.left().ray(pair.left.centroid).unwrap();
                assert!(((p - o).normalize() - dir.into_inner()).norm() < 1e-9);
                let r0 = last_range[i].unwrap();
                match expected.filter(|_| i == 0) {
                    Some(e) => {
                        let re = (e - origin).norm();
                        assert!(
                            (re - r0).abs() > 0.01,
                            "frame {t}: the expected range {re} m differs from the last {r0} m"
                        );
                        assert!(
                            (range - re).abs() < 1e-9,
                            "frame {t}: hand at {range} m, expected {re} m"
                        );
                        held_at_expected += 1;
                    }
                    None => {
                        assert!(
                            (range - r0).abs() < 1e-9,
                            "frame {t}: part {i} at {range} m, was {r0} m"
                        );
                        held_at_last[i] += 1;
                    }
                }
            } else {
                assert!(
                    (p - pair.point).norm() < 1e-12,
                    "frame {t}: measured pairs as triangulated"
                );
            }
            last_range[i] = Some(range);
        }
    }
    assert!(
        held_at_expected >= 5 && held_at_last[0] >= 5 && held_at_last[2] >= 10,
        "{held_at_expected} frames held at the expected range, {held_at_last:?} at the last"
    );
}

/// A hand (r = 5 px) moving at (3, −3) px/frame comes over a small still patch of the
/// background (r = 2.9 px at (60, 55)) and merges with it; then it turns (to (3, 2)
/// px/frame) and shrinks (r = 4 px: it turns its back to the cameras) while its sleeve
/// hides the patch (from frame 14). The hand's prediction leaves the blob's box, and
/// the patch's track, held inside the merged blob, is nearer the blob and takes it: a
/// sticky merge of one track. It ends once the blob's box has moved off the patch, and
/// the hand's blob gets a track of its own. Before, the patch's track was held at the
/// box's edge, dragged along with the hand's blob for good, and no track was born for
/// the hand (an oac-demo scene lost the right hand this way for 376 frames).
#[test]
fn a_blob_that_moves_off_a_lone_merged_track_is_not_its_detection() {
    let hand = |t: usize| {
        let t = t as f64;
        if t <= 13.0 {
            Point2::new(20.0 + 3.0 * t, 95.0 - 3.0 * t)
        } else {
            Point2::new(59.0 + 3.0 * (t - 13.0), 56.0 + 2.0 * (t - 13.0))
        }
    };
    let patch = (60.0, 55.0, 2.9);
    let mut ex = BlobExtractor::new();
    let mut tr = BlobTracker::new(TrackerParams::default()).unwrap();
    let mut merged = Vec::new();
    for t in 0..30 {
        let h = hand(t);
        let mut discs = vec![(h.x, h.y, if t <= 13 { 5.0 } else { 4.0 })];
        if t <= 13 {
            discs.push(patch);
        }
        let blobs = blobs_of(&mut ex, &discs);
        tr.update(&blobs).unwrap();
        if tr.tracks().iter().any(|k| k.state == TrackState::Merged) {
            merged.push(t);
        }
        if t >= 16 {
            // The blob is one disc: its centroid is the disc's centre.
            assert!(
                tr.tracks()
                    .iter()
                    .any(|k| k.state == TrackState::Measured && (k.position - h).norm() < 1e-9),
                "frame {t}: no track measured at the hand {h}: {:?}",
                tr.tracks()
            );
        }
    }
    // The merge while the patch is in the hand's blob (to frame 13), held while the
    // blob's box still contains the patch (frames 14 and 15), none after.
    assert_eq!(merged, vec![12, 13, 14, 15]);
}
