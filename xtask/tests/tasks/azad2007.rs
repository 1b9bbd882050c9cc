use xtask::azad2007::*;

#[test]
fn frames_are_spread_evenly_and_within_range() {
    assert_eq!(spread(0, 15, 6), vec![0, 3, 6, 9, 12, 15]);
    assert_eq!(spread(10, 39, 2), vec![10, 39]);
    assert_eq!(spread(5, 5, 4), vec![5]);
    assert_eq!(spread(0, 2, 6), vec![0, 1, 2]);
    assert!(spread(3, 9, 0).is_empty());
}

#[test]
fn the_median_follows_the_library_convention() {
    let mut v = vec![4.0, 1.0, 3.0, 2.0];
    // round(3 · 0.5) = 2 → the third smallest.
    assert_eq!(median_of(&mut v), 3.0);
    assert!(median_of(&mut []).is_nan());
}

#[test]
fn tolerances_are_generous_but_finite() {
    assert_eq!(error_metric(2.0, "cm").tol, 1.0);
    assert_eq!(error_metric(20.0, "cm").tol, 5.0);
    assert_eq!(frames_metric(0).tol, 3.0);
    assert_eq!(frames_metric(40).tol, 10.0);
    assert_eq!(error_metric(13.4324, "cm").tol, 3.4);
    assert!(finite(f64::NAN, "x").is_err());
}
