//! The likelihood functions on hand-made maps (values worked out by hand).

#![allow(clippy::unwrap_used)]

use mocap_pf::cues::{
    distance_sum, distance_sum_along_rays, edge_error, region_error, CueParams, EdgeForm, MapRef,
};
use mocap_pf::Error;
use nalgebra::{Point2, Point3};

/// A 10 × 4 map that is 1 in column 3, 0.5 in column 6 and 0 elsewhere.
fn map_data() -> Vec<f32> {
    let mut d = vec![0.0f32; 40];
    for y in 0..4 {
        d[y * 10 + 3] = 1.0;
        d[y * 10 + 6] = 0.5;
    }
    d
}

#[test]
fn maps_are_read_at_the_nearest_pixel_and_zero_outside() {
    let d = map_data();
    let m = MapRef::new(&d, 10, 4).unwrap();
    assert_eq!(m.at(&Point2::new(3.0, 1.0)), 1.0);
    assert_eq!(m.at(&Point2::new(3.49, 2.2)), 1.0);
    assert_eq!(m.at(&Point2::new(3.5, 2.2)), 0.0); // rounds to column 4
    assert_eq!(m.at(&Point2::new(2.5, 0.0)), 1.0); // rounds half up to column 3
    assert_eq!(m.at(&Point2::new(-0.6, 0.0)), 0.0);
    assert_eq!(m.at(&Point2::new(3.0, 3.6)), 0.0); // row 4 does not exist
    assert_eq!(m.at(&Point2::new(f64::NAN, 0.0)), 0.0);
    assert_eq!(m.at(&Point2::new(3.0, f64::INFINITY)), 0.0);
}

#[test]
fn edge_and_region_errors_follow_their_formulas() {
    let d = map_data();
    let m = MapRef::new(&d, 10, 4).unwrap();
    let on: Vec<_> = (0..4).map(|y| Point2::new(3.0, y as f64)).collect();
    let half: Vec<_> = (0..4).map(|y| Point2::new(6.0, y as f64)).collect();
    let off: Vec<_> = (0..4).map(|y| Point2::new(8.0, y as f64)).collect();
    for form in [EdgeForm::Ssd, EdgeForm::Sad] {
        assert_eq!(edge_error(&m, &on, form), 0.0);
        assert_eq!(edge_error(&m, &off, form), 1.0);
        assert_eq!(edge_error(&m, &[], form), 1.0);
    }
    // g = 0.5 everywhere: SSD (1 − 0.5)² = 0.25, SAD 1 − 0.5 = 0.5.
    assert_eq!(edge_error(&m, &half, EdgeForm::Ssd), 0.25);
    assert_eq!(edge_error(&m, &half, EdgeForm::Sad), 0.5);
    // Two points on the edge, two off: SSD (0 + 0 + 1 + 1) / 4, SAD 1 − 2/4.
    let mixed = [on[0], on[1], off[0], off[1]];
    assert_eq!(edge_error(&m, &mixed, EdgeForm::Ssd), 0.5);
    assert_eq!(edge_error(&m, &mixed, EdgeForm::Sad), 0.5);
    assert_eq!(region_error(&m, &half), 0.25);
}

#[test]
fn the_distance_cue_ignores_missing_entities() {
    let model = [
        Point3::new(0.0, 0.0, 0.0),
        Point3::new(1.0, 0.0, 0.0),
        Point3::new(0.0, 0.0, 2.0),
    ];
    let observed = [
        Some(Point3::new(0.0, 0.3, 0.4)), // 0.25 m²
        None,                             // c = 0 in the paper: no term
        Some(Point3::new(0.0, 0.0, 1.0)), // 1 m²
    ];
    assert!((distance_sum(&model, &observed) - 1.25).abs() < 1e-12);
    // Along the rays from the origin: weight 1 is the same sum. Both differences lie
    // on their rays (the hand's 0.5 m from (0, 0.3, 0.4) back to the origin, the
    // head's 1 m along z), so weight 0.5 quarters them: 0.0625 + 0.25 m².
    let origin = Point3::new(0.0, 0.0, 0.0);
    assert!((distance_sum_along_rays(&model, &observed, &origin, 1.0) - 1.25).abs() < 1e-12);
    assert!((distance_sum_along_rays(&model, &observed, &origin, 0.5) - 0.3125).abs() < 1e-12);
    // A difference across the ray is not weighted: the hand 0.5 m across its ray
    // (direction (0, 0.8, −0.6)) counts 0.25 m², the head 0.1² · 1 m².
    let across = [Point3::new(0.0, 0.7, 0.1), model[1], model[2]];
    assert!((distance_sum_along_rays(&across, &observed, &origin, 0.1) - 0.26).abs() < 1e-12);
    assert_eq!(distance_sum(&model, &[None; 3]), 0.0);
    let p = CueParams {
        sigma_g: 0.5,
        sigma_r: 0.5,
        sigma_d: 0.1,
        edge_form: EdgeForm::Sad,
        depth_weight: 1.0,
    };
    p.check().unwrap();
    // ln p_d = −1.25 / (2 · 0.01), ln p_g = −0.5 / (2 · 0.25).
    assert!((p.ln_distance(1.25) + 62.5).abs() < 1e-9);
    assert!((p.ln_edge(0.5) + 1.0).abs() < 1e-12);
    assert!((p.ln_region(0.25) + 0.5).abs() < 1e-12);
}

#[test]
fn bad_maps_and_widths_are_errors() {
    let d = map_data();
    assert!(matches!(
        MapRef::new(&d, 10, 5),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        MapRef::new(&d, 0, 4),
        Err(Error::Degenerate { .. })
    ));
    // Sizes of 2^31 and more are refused before the data length is looked at.
    assert!(matches!(
        MapRef::new(&d, 1 << 31, 1),
        Err(Error::InvalidParameter { .. })
    ));
    let mut p = CueParams {
        sigma_g: 0.5,
        sigma_r: 0.5,
        sigma_d: 0.1,
        edge_form: EdgeForm::Ssd,
        depth_weight: 1.0,
    };
    p.sigma_d = 0.0;
    assert!(matches!(
        p.check(),
        Err(Error::InvalidParameter {
            name: "sigma_d",
            ..
        })
    ));
    p.sigma_d = 0.1;
    p.sigma_g = f64::NAN;
    assert!(matches!(
        p.check(),
        Err(Error::InvalidParameter {
            name: "sigma_g",
            ..
        })
    ));
}
