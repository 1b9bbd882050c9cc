//! Public-API tests of `splines_lwr::bspline` and `splines_lwr::banded`: the B-spline
//! basis (partition of unity, derivatives, known values), spline evaluation, knot
//! insertion, re-timing, least-squares fitting and the band Cholesky solver.

use approx::assert_relative_eq;
use nalgebra::DMatrix;
use proptest::prelude::*;
use splines_lwr::banded::{BandedCholesky, BandedSpd};
use splines_lwr::bspline::{
    accumulate_normal_equations, accumulate_rows, basis_funs, fit, solve_normal_equations, BSpline,
    KnotVector, RowBlock, BASIS_BUF_LEN, MAX_DEGREE,
};
use splines_lwr::Error;

// ---------------------------------------------------------------------------------
// Strategies and helpers
// ---------------------------------------------------------------------------------

/// Clamped knot vectors on [0, 1] of degree 1..=5 whose interior knots sit on the grid
/// k/20 (so repeated knots occur), with multiplicities capped at the degree.
fn knot_vector() -> impl Strategy<Value = KnotVector> {
    (1usize..=5, prop::collection::vec(1u32..20, 0..12)).prop_map(|(degree, mut ks)| {
        ks.sort_unstable();
        let mut interior: Vec<f64> = Vec::new();
        for k in ks {
            let t = f64::from(k) / 20.0;
            if interior.iter().filter(|&&x| x == t).count() < degree {
                interior.push(t);
            }
        }
        KnotVector::clamped(degree, 0.0, 1.0, &interior).expect("valid by construction")
    })
}

/// Distinct knot values of `kv` (the span boundaries).
fn breakpoints(kv: &KnotVector) -> Vec<f64> {
    let mut b = kv.knots().to_vec();
    b.dedup();
    b
}

/// A point inside non-empty span `which` (mod the number of spans) at `frac` ∈ (0, 1)
/// of its width, with the span's width.
fn point_in_span(kv: &KnotVector, which: usize, frac: f64) -> (f64, f64) {
    let b = breakpoints(kv);
    let i = which % (b.len() - 1);
    let w = b[i + 1] - b[i];
    (b[i] + frac * w, w)
}

/// Basis values and derivatives at `t` (rows of `degree + 1`), with the span.
fn basis(kv: &KnotVector, t: f64) -> (usize, [f64; BASIS_BUF_LEN]) {
    let mut out = [0.0; BASIS_BUF_LEN];
    let span = basis_funs(kv, t, 3, &mut out).expect("inside the domain");
    (span, out)
}

/// Binomial coefficient.
fn binom(n: u32, k: u32) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// Bernstein polynomial b_{k,n}(t) (0 outside 0..=n).
fn bernstein(n: u32, k: i64, t: f64) -> f64 {
    if k < 0 || k > i64::from(n) {
        return 0.0;
    }
    let k = k as u32;
    binom(n, k) * t.powi(k as i32) * (1.0 - t).powi((n - k) as i32)
}

/// A spline on `kv` with deterministic pseudo-random coefficients in [−1, 1].
fn spline_on(kv: &KnotVector, dim: usize, seed: u64) -> BSpline {
    let mut x = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    let coef: Vec<f64> = (0..kv.num_basis() * dim)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        })
        .collect();
    BSpline::new(kv.clone(), dim, coef).expect("sizes agree")
}

/// `n` parameters spread over [start, end] (both included).
fn linspace(start: f64, end: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i + 1 == n {
                end
            } else {
                start + (end - start) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// Samples of `s` at `params`, row-major.
fn samples(s: &BSpline, params: &[f64]) -> Vec<f64> {
    params
        .iter()
        .flat_map(|&t| s.eval(t).expect("inside"))
        .collect()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

// ---------------------------------------------------------------------------------
// Basis functions
// ---------------------------------------------------------------------------------

proptest! {
    /// Σ_k B_k(t) = 1 and B_k(t) ≥ 0 on the whole domain (de Boor, ch. IX), and
    /// Σ_k B_k^(r)(t) = 0 for r = 1..3 (derivative of the constant 1).
    #[test]
    fn partition_of_unity_and_non_negativity(kv in knot_vector(), t in 0.0f64..=1.0) {
        let p = kv.degree();
        let (span, out) = basis(&kv, t);
        prop_assert!(span >= p && span < kv.num_basis());
        let values = &out[..=p];
        prop_assert!((values.iter().sum::<f64>() - 1.0).abs() < 1e-13);
        prop_assert!(values.iter().all(|&b| b >= -1e-15), "{values:?}");
        for r in 1..=3 {
            let row = &out[r * (p + 1)..(r + 1) * (p + 1)];
            let scale = row.iter().map(|x| x.abs()).fold(1.0, f64::max);
            prop_assert!(row.iter().sum::<f64>().abs() < 1e-11 * scale, "order {r}: {row:?}");
        }
    }

    /// The end points: B_0(start) = 1, B_{n−1}(end) = 1 (clamped knots).
    #[test]
    fn clamped_ends_interpolate(kv in knot_vector()) {
        let p = kv.degree();
        let (s0, out0) = basis(&kv, 0.0);
        prop_assert_eq!(s0, p);
        prop_assert!((out0[0] - 1.0).abs() < 1e-15);
        let (s1, out1) = basis(&kv, 1.0);
        prop_assert_eq!(s1, kv.num_basis() - 1);
        prop_assert!((out1[p] - 1.0).abs() < 1e-15);
    }

    /// Derivatives of order r = 1..3 against central differences of order r − 1 inside a
    /// span (where every basis function is one polynomial).
    #[test]
    fn basis_derivatives_match_finite_differences(
        kv in knot_vector(), which in 0usize..64, frac in 0.2f64..0.8,
    ) {
        let p = kv.degree();
        let (t, w) = point_in_span(&kv, which, frac);
        let h = 1e-5 * w;
        let (span, mid) = basis(&kv, t);
        let (span_p, plus) = basis(&kv, t + h);
        let (span_m, minus) = basis(&kv, t - h);
        prop_assert!(span == span_p && span == span_m);
        for r in 1..=3 {
            let exact = &mid[r * (p + 1)..(r + 1) * (p + 1)];
            let lower = (r - 1) * (p + 1);
            let scale = exact.iter().chain(&mid[lower..lower + p + 1])
                .map(|x| x.abs()).fold(1.0, f64::max);
            for a in 0..=p {
                let fd = (plus[lower + a] - minus[lower + a]) / (2.0 * h);
                prop_assert!(
                    (fd - exact[a]).abs() < 1e-5 * scale / w,
                    "order {r}, basis {a}: fd {fd} vs {}", exact[a]
                );
            }
        }
    }

    /// A vector-valued spline's derivatives against central differences of its values
    /// (order 1), its first (order 2) and second (order 3) derivatives.
    #[test]
    fn spline_derivatives_match_finite_differences(
        kv in knot_vector(), which in 0usize..64, frac in 0.2f64..0.8, seed in 0u64..1000,
    ) {
        let s = spline_on(&kv, 3, seed);
        let (t, w) = point_in_span(&kv, which, frac);
        let h = 1e-5 * w;
        let mut all = [0.0; 12];
        s.derivatives_into(t, 3, &mut all).expect("sizes agree");
        for r in 1..=3 {
            let exact = s.derivative(t, r).expect("inside");
            prop_assert_eq!(&exact[..], &all[r * 3..(r + 1) * 3]);
            let plus = s.derivative(t + h, r - 1).expect("inside");
            let minus = s.derivative(t - h, r - 1).expect("inside");
            let lower = s.derivative(t, r - 1).expect("inside");
            let scale = exact.iter().chain(&lower).map(|x| x.abs()).fold(1.0, f64::max);
            for c in 0..3 {
                let fd = (plus[c] - minus[c]) / (2.0 * h);
                prop_assert!((fd - exact[c]).abs() < 1e-5 * scale / w,
                    "order {r}, coordinate {c}: fd {fd} vs {}", exact[c]);
            }
        }
    }
}

/// Degree 2 on {0,0,0,1,2,3,3,3} at t = 1.5: B_1, B_2, B_3 = 1/8, 3/4, 1/8 (hand
/// computation: (2 − t)²/2, 1 − B_1 − B_3, (t − 1)²/2).
#[test]
fn quadratic_de_boor_values() {
    let kv = KnotVector::new(2, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 3.0]).expect("valid");
    assert_eq!(kv.num_basis(), 5);
    let mut out = [0.0; 3];
    let span = basis_funs(&kv, 1.5, 0, &mut out).expect("inside");
    assert_eq!(span, 3, "B_1, B_2, B_3 are the non-zero functions");
    for (got, want) in out.iter().zip([0.125, 0.75, 0.125]) {
        assert_relative_eq!(*got, want, epsilon = 1e-15);
    }
    // At t = 0.5 (span [0, 1)): B_0 = (1 − t)², B_1 = t(1 − t) + t(2 − t)/2 = 0.625,
    // B_2 = t²/2 (hand computation).
    let span = basis_funs(&kv, 0.5, 0, &mut out).expect("inside");
    assert_eq!(span, 2);
    for (got, want) in out.iter().zip([0.25, 0.625, 0.125]) {
        assert_relative_eq!(*got, want, epsilon = 1e-15);
    }
}

/// The clamped quintic on {0×6, 1×6} (paper 01's initial basis K₁) is the Bernstein
/// basis: B_k(t) = C(5, k) tᵏ (1 − t)⁵⁻ᵏ, B_k'(t) = 5 (b_{k−1,4} − b_{k,4}),
/// B_k''(t) = 20 (b_{k−2,3} − 2 b_{k−1,3} + b_{k,3}).
#[test]
fn quintic_single_span_is_bernstein() {
    let kv = KnotVector::clamped(5, 0.0, 1.0, &[]).expect("valid");
    assert_eq!(kv.num_basis(), 6);
    for t in [0.0, 0.1, 0.25, 0.5, 0.7, 0.9, 1.0] {
        let (span, out) = basis(&kv, t);
        assert_eq!(span, 5);
        for k in 0..6i64 {
            let v = bernstein(5, k, t);
            let d1 = 5.0 * (bernstein(4, k - 1, t) - bernstein(4, k, t));
            let d2 =
                20.0 * (bernstein(3, k - 2, t) - 2.0 * bernstein(3, k - 1, t) + bernstein(3, k, t));
            let k = k as usize;
            assert_relative_eq!(out[k], v, epsilon = 1e-14);
            assert_relative_eq!(out[6 + k], d1, epsilon = 1e-12);
            assert_relative_eq!(out[12 + k], d2, epsilon = 1e-11);
        }
    }
}

/// Degree-1 basis functions are hat functions; derivatives above the degree are zero.
#[test]
fn linear_hats_and_high_derivatives_vanish() {
    let kv = KnotVector::clamped(1, 0.0, 2.0, &[0.5]).expect("valid");
    let (span, out) = basis(&kv, 1.25);
    assert_eq!(span, 2);
    assert_relative_eq!(out[0], 0.5, epsilon = 1e-15); // (2 − 1.25) / 1.5
    assert_relative_eq!(out[1], 0.5, epsilon = 1e-15);
    assert_relative_eq!(out[2], -1.0 / 1.5, epsilon = 1e-15);
    assert_relative_eq!(out[3], 1.0 / 1.5, epsilon = 1e-15);
    assert!(out[4..8].iter().all(|&x| x == 0.0));
}

#[test]
fn basis_funs_rejects_bad_arguments() {
    let kv = KnotVector::uniform(5, 0.0, 1.0, 3).expect("valid");
    let mut small = [0.0; 6];
    assert!(matches!(
        basis_funs(&kv, 0.5, 1, &mut small),
        Err(Error::DimensionMismatch { .. })
    ));
    let mut out = [0.0; BASIS_BUF_LEN];
    assert!(matches!(
        basis_funs(&kv, 0.5, 4, &mut out),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        basis_funs(&kv, -0.1, 0, &mut out),
        Err(Error::OutsideDomain { .. })
    ));
    assert!(matches!(
        basis_funs(&kv, f64::INFINITY, 0, &mut out),
        Err(Error::NonFinite { .. })
    ));
}

// ---------------------------------------------------------------------------------
// Knot vectors
// ---------------------------------------------------------------------------------

#[test]
fn knot_vector_accessors() {
    let kv = KnotVector::clamped(3, 0.0, 2.0, &[0.5, 0.5, 1.5]).expect("valid");
    assert_eq!(kv.degree(), 3);
    assert_eq!(kv.knots().len(), 11);
    assert_eq!(kv.num_basis(), 7);
    assert_eq!(kv.domain(), (0.0, 2.0));
    assert_eq!(kv.interior(), &[0.5, 0.5, 1.5]);
    assert_eq!(kv.multiplicity(0.5), 2);
    assert_eq!(kv.multiplicity(0.0), 4);
    assert_eq!(kv.multiplicity(0.7), 0);
    assert_relative_eq!(kv.min_gap(), 0.5);
    assert_relative_eq!(kv.nearest_knot_distance(0.6), 0.1, epsilon = 1e-15);
    assert_relative_eq!(kv.nearest_knot_distance(1.9), 0.1, epsilon = 1e-15);
    assert_eq!(kv.nearest_knot_distance(1.5), 0.0);

    let u = KnotVector::uniform(5, 0.0, 1.0, 4).expect("valid");
    assert_eq!(u.interior(), &[0.25, 0.5, 0.75]);
    assert_eq!(u.num_basis(), 9);
    assert!(KnotVector::uniform(5, 0.0, 1.0, 0).is_err());
    assert!(KnotVector::clamped(5, 1.0, 1.0, &[]).is_err());
    assert!(KnotVector::clamped(5, 0.0, f64::NAN, &[]).is_err());
    assert!(matches!(
        KnotVector::clamped(2, 0.0, 1.0, &[0.5, f64::NAN]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        KnotVector::clamped(2, 0.0, 1.0, &[1.5]),
        Err(Error::InvalidKnots { index: 3, .. })
    ));
    assert!(KnotVector::clamped(MAX_DEGREE, 0.0, 1.0, &[]).is_ok());
    assert!(KnotVector::clamped(MAX_DEGREE + 1, 0.0, 1.0, &[]).is_err());
}

#[test]
fn with_knot_checks_domain_and_multiplicity() {
    let kv = KnotVector::clamped(2, 0.0, 1.0, &[0.5]).expect("valid");
    let k2 = kv.with_knot(0.5).expect("multiplicity 2 = degree");
    assert_eq!(k2.interior(), &[0.5, 0.5]);
    assert!(matches!(k2.with_knot(0.5), Err(Error::InvalidKnots { .. })));
    assert!(matches!(kv.with_knot(0.0), Err(Error::InvalidKnots { .. })));
    assert!(matches!(kv.with_knot(1.0), Err(Error::InvalidKnots { .. })));
    assert!(matches!(
        kv.with_knot(1.5),
        Err(Error::OutsideDomain { .. })
    ));
    assert!(matches!(
        kv.with_knot(f64::NAN),
        Err(Error::NonFinite { .. })
    ));
    let k3 = kv.with_knot(0.25).expect("new knot");
    assert_eq!(k3.interior(), &[0.25, 0.5]);
}

#[test]
fn serde_round_trip_and_validation() {
    let kv = KnotVector::clamped(5, 0.0, 1.0, &[0.3, 0.6]).expect("valid");
    let s = spline_on(&kv, 2, 7);
    let json = serde_json::to_string(&s).expect("serialise");
    let back: BSpline = serde_json::from_str(&json).expect("deserialise");
    assert_eq!(back, s);
    // An unclamped or short knot vector, or wrong coefficient count, is rejected.
    assert!(serde_json::from_str::<KnotVector>(r#"{"degree":2,"knots":[0,0,1,1]}"#).is_err());
    assert!(
        serde_json::from_str::<KnotVector>(r#"{"degree":1,"knots":[0,0,0.5,0.5,0.5,1,1]}"#)
            .is_err()
    );
    let bad = r#"{"knots":{"degree":1,"knots":[0,0,1,1]},"dim":1,"coefficients":[1]}"#;
    assert!(serde_json::from_str::<BSpline>(bad).is_err());
    let a = random_spd(10, 3, 5);
    let back: BandedSpd =
        serde_json::from_str(&serde_json::to_string(&a).expect("serialise")).expect("load");
    assert_eq!(back, a);
    assert!(serde_json::from_str::<BandedSpd>(r#"{"n":3,"bw":1,"data":[1,2,3]}"#).is_err());
}

// ---------------------------------------------------------------------------------
// Splines: evaluation, insertion, re-timing
// ---------------------------------------------------------------------------------

#[test]
fn spline_construction_and_evaluation_checks() {
    let kv = KnotVector::uniform(3, 0.0, 1.0, 2).expect("valid");
    assert!(BSpline::new(kv.clone(), 0, vec![]).is_err());
    assert!(matches!(
        BSpline::new(kv.clone(), 2, vec![0.0; 9]),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        BSpline::new(kv.clone(), 1, vec![0.0, 1.0, f64::NAN, 0.0, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    // Coefficients all equal to c give the constant c (partition of unity).
    let s = BSpline::new(kv, 2, [1.5, -2.0].repeat(5)).expect("valid");
    for t in [0.0, 0.3, 0.5, 1.0] {
        let v = s.eval(t).expect("inside");
        assert_relative_eq!(v[0], 1.5, epsilon = 1e-14);
        assert_relative_eq!(v[1], -2.0, epsilon = 1e-14);
        assert!(s.derivative(t, 1).expect("inside")[0].abs() < 1e-12);
    }
    let mut wrong = [0.0; 3];
    assert!(s.eval_into(0.5, &mut wrong).is_err());
    assert!(s.derivative(0.5, 4).is_err());
    assert!(s.eval(1.1).is_err());
    let grid = s.sample(5).expect("n ≥ 1");
    assert_eq!(grid.len(), 10);
    assert!(s.sample(0).is_err());
    assert_eq!(s.coefficient(4), Some(&[1.5, -2.0][..]));
    assert_eq!(s.coefficient(5), None);
}

/// The curve starts at its first coefficient and ends at its last (clamped knots), and a
/// spline's end derivative is p/(u_{p+1} − u_1)·(b_1 − b_0) (de Boor, ch. IX).
#[test]
fn clamped_end_conditions() {
    let kv = KnotVector::clamped(5, 0.0, 2.0, &[0.4, 1.0, 1.5]).expect("valid");
    let s = spline_on(&kv, 2, 11);
    let c = s.coefficients();
    let n = kv.num_basis();
    let start = s.eval(0.0).expect("in");
    assert_relative_eq!(start[0], c[0], epsilon = 1e-14);
    assert_relative_eq!(start[1], c[1], epsilon = 1e-14);
    let end = s.eval(2.0).expect("in");
    assert_relative_eq!(end[0], c[2 * (n - 1)], epsilon = 1e-14);
    assert_relative_eq!(end[1], c[2 * n - 1], epsilon = 1e-14);
    let d0 = s.derivative(0.0, 1).expect("in");
    for i in 0..2 {
        assert_relative_eq!(d0[i], 5.0 / 0.4 * (c[2 + i] - c[i]), epsilon = 1e-12);
    }
}

proptest! {
    /// Knot insertion nests the spline spaces: Boehm's algorithm gives the same curve on
    /// the refined knots, and fitting samples of the coarse spline on the refined knot
    /// vector reproduces it exactly.
    #[test]
    fn knot_insertion_nests_spaces(kv in knot_vector(), t in 0.01f64..0.99, seed in 0u64..1000) {
        prop_assume!(kv.multiplicity(t) < kv.degree());
        let coarse = spline_on(&kv, 2, seed);
        let refined_kv = kv.with_knot(t).expect("admissible");
        prop_assert_eq!(refined_kv.num_basis(), kv.num_basis() + 1);
        let refined = coarse.with_knot(t).expect("admissible");
        prop_assert_eq!(refined.knots(), &refined_kv);
        let params = linspace(0.0, 1.0, 400);
        let want = samples(&coarse, &params);
        prop_assert!(max_abs_diff(&samples(&refined, &params), &want) < 1e-12);
        let fitted = fit(&refined_kv, &params, &want, 2).expect("well posed");
        prop_assert!(max_abs_diff(&samples(&fitted, &params), &want) < 1e-9);
        prop_assert!(max_abs_diff(fitted.coefficients(), refined.coefficients()) < 1e-7);
    }

    /// Re-timing (paper 01 eq. 12): S_T(T·s) = S(s) and S_T^(r)(T·s) = S^(r)(s) / Tʳ.
    #[test]
    fn retimed_spline_scales_time(
        kv in knot_vector(), s in 0.0f64..=1.0, duration in 0.05f64..20.0, seed in 0u64..1000,
    ) {
        let sp = spline_on(&kv, 3, seed);
        let rt = sp.retimed(duration).expect("positive duration");
        prop_assert_eq!(rt.coefficients(), sp.coefficients());
        prop_assert!((rt.domain().1 - duration).abs() < 1e-15 * duration);
        // The end parameter must map to the end knot exactly.
        let t = if s == 1.0 { rt.domain().1 } else { (s * duration).min(rt.domain().1) };
        for r in 0..=3 {
            let a = sp.derivative(s, r).expect("inside");
            let b = rt.derivative(t, r).expect("inside");
            let scale = duration.powi(r as i32);
            for (x, y) in a.iter().zip(&b) {
                prop_assert!((x / scale - y).abs() <= 1e-9 * (1.0 + x.abs() / scale),
                    "order {r}: {x} / {scale} vs {y}");
            }
        }
    }
}

#[test]
fn retiming_rejects_bad_durations() {
    let s = spline_on(&KnotVector::clamped(5, 0.0, 1.0, &[]).expect("valid"), 1, 1);
    for d in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(s.retimed(d), Err(Error::InvalidParameter { .. })));
    }
}

// ---------------------------------------------------------------------------------
// Fitting
// ---------------------------------------------------------------------------------

proptest! {
    /// Data sampled from a spline in the same space are reproduced exactly.
    #[test]
    fn fit_reproduces_splines_in_the_space(kv in knot_vector(), seed in 0u64..1000) {
        let s = spline_on(&kv, 3, seed);
        let params = linspace(0.0, 1.0, 300);
        let pts = samples(&s, &params);
        let f = fit(&kv, &params, &pts, 3).expect("dense data");
        prop_assert!(max_abs_diff(f.coefficients(), s.coefficients()) < 1e-8);
    }
}

/// A quintic polynomial lies in the clamped quintic space on {0×6, 1×6} (the Bernstein
/// basis), and in every refinement of it: the fit is exact.
#[test]
fn fit_quintic_polynomials_exactly() {
    let poly = |t: f64| {
        [
            1.0 - 2.0 * t + 3.0 * t.powi(3) - 4.0 * t.powi(5),
            0.5 * t.powi(4) + t * t,
        ]
    };
    for interior in [&[][..], &[0.2, 0.3, 0.31, 0.7, 0.7, 0.95][..]] {
        let kv = KnotVector::clamped(5, 0.0, 1.0, interior).expect("valid");
        let params = linspace(0.0, 1.0, 501);
        let pts: Vec<f64> = params.iter().flat_map(|&t| poly(t)).collect();
        let f = fit(&kv, &params, &pts, 2).expect("dense data");
        for t in linspace(0.0, 1.0, 97) {
            let v = f.eval(t).expect("inside");
            let w = poly(t);
            assert_relative_eq!(v[0], w[0], epsilon = 1e-10);
            assert_relative_eq!(v[1], w[1], epsilon = 1e-10);
        }
    }
    // On the single span, the coefficients are the Bernstein coefficients of the
    // polynomial: for p(t) = t⁵ they are (0, 0, 0, 0, 0, 1).
    let kv = KnotVector::clamped(5, 0.0, 1.0, &[]).expect("valid");
    let params = linspace(0.0, 1.0, 50);
    let pts: Vec<f64> = params.iter().map(|t| t.powi(5)).collect();
    let f = fit(&kv, &params, &pts, 1).expect("dense data");
    let want = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0];
    assert!(
        max_abs_diff(f.coefficients(), &want) < 1e-11,
        "{:?}",
        f.coefficients()
    );
}

#[test]
fn fit_with_too_few_points_or_an_empty_span_is_singular() {
    let kv = KnotVector::clamped(3, 0.0, 1.0, &[0.2, 0.4, 0.6, 0.8]).expect("valid");
    // 8 basis functions; data only on [0.8, 1]: B_0 … B_3 (supports inside [0, 0.8])
    // see none, and the pre-check names the first.
    let params: Vec<f64> = linspace(0.8, 1.0, 50);
    let pts = params.clone();
    match fit(&kv, &params, &pts, 1) {
        Err(Error::Singular { reason }) => assert!(reason.contains("basis function 0"), "{reason}"),
        other => panic!("expected Singular, got {other:?}"),
    }
    // Data in every support but too few of them (8 basis functions, 7 points): the
    // system is rank deficient and a Cholesky pivot fails.
    let params = [0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.0];
    match fit(&kv, &params, &params, 1) {
        Err(Error::Singular { reason }) => assert!(reason.contains("basis function"), "{reason}"),
        other => panic!("expected Singular, got {other:?}"),
    }
    // No data in [0.3, 0.7] with cubic knots every 0.1: B_6 lives on [0.3, 0.7] only.
    let interior: Vec<f64> = (1..10).map(|i| f64::from(i) / 10.0).collect();
    let kv = KnotVector::clamped(3, 0.0, 1.0, &interior).expect("valid");
    let params: Vec<f64> = linspace(0.0, 1.0, 201)
        .into_iter()
        .filter(|&t| !(0.29..=0.71).contains(&t))
        .collect();
    match fit(&kv, &params, &params, 1) {
        Err(Error::Singular { reason }) => {
            assert!(
                reason.contains("basis function 6 (support [0.3, 0.7])"),
                "{reason}"
            )
        }
        other => panic!("expected Singular, got {other:?}"),
    }
}

#[test]
fn fit_rejects_bad_input() {
    let kv = KnotVector::clamped(5, 0.0, 1.0, &[]).expect("valid");
    let params = linspace(0.0, 1.0, 20);
    let pts = params.clone();
    assert!(matches!(fit(&kv, &[], &[], 1), Err(Error::Empty { .. })));
    let mut outside = params.clone();
    outside[3] = 1.5;
    assert!(matches!(
        fit(&kv, &outside, &pts, 1),
        Err(Error::OutsideDomain { t, .. }) if t == 1.5
    ));
    let mut nan_param = params.clone();
    nan_param[2] = f64::NAN;
    assert!(matches!(
        fit(&kv, &nan_param, &pts, 1),
        Err(Error::NonFinite { .. })
    ));
    let mut nan_point = pts.clone();
    nan_point[5] = f64::NAN;
    assert!(matches!(
        fit(&kv, &params, &nan_point, 1),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        fit(&kv, &params, &pts[1..], 1),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(fit(&kv, &params, &pts, 0).is_err());
}

/// Derivative rows (paper 01 footnote 3): with positions and velocities of the same
/// spline at normalised times s = t/T, velocities given in d/dt units and scale 1/T,
/// the fit is exact; a block of rows that is inconsistent with the positions pulls the
/// fit towards it; errors leave the system unchanged.
#[test]
fn normal_equations_with_derivative_rows() {
    let kv = KnotVector::clamped(5, 0.0, 1.0, &[0.3, 0.55, 0.8]).expect("valid");
    let s = spline_on(&kv, 2, 3);
    let duration = 1.7;
    let params = linspace(0.0, 1.0, 120);
    let pos = samples(&s, &params);
    let vel: Vec<f64> = params
        .iter()
        .flat_map(|&u| {
            s.derivative(u, 1)
                .expect("inside")
                .into_iter()
                .map(|v| v / duration)
        })
        .collect();
    let acc: Vec<f64> = params
        .iter()
        .flat_map(|&u| {
            s.derivative(u, 2)
                .expect("inside")
                .into_iter()
                .map(|a| a / (duration * duration))
        })
        .collect();
    let nb = kv.num_basis();
    let mut ata = BandedSpd::new(nb, kv.degree());
    let mut atb = vec![0.0; nb * 2];
    accumulate_normal_equations(
        &kv,
        &params,
        &pos,
        2,
        0.5,
        Some((&vel, 1, 1.0 / duration)),
        &mut ata,
        &mut atb,
    )
    .expect("valid");
    accumulate_rows(
        &kv,
        RowBlock {
            params: &params,
            targets: &acc,
            order: 2,
            scale: 1.0 / (duration * duration),
        },
        2,
        0.5,
        &mut ata,
        &mut atb,
    )
    .expect("valid");
    // Errors do not touch the system.
    let (before_a, before_b) = (ata.clone(), atb.clone());
    let mut bad_params = params.clone();
    bad_params[100] = 2.0;
    assert!(accumulate_normal_equations(
        &kv,
        &bad_params,
        &pos,
        2,
        1.0,
        Some((&vel, 1, 1.0)),
        &mut ata,
        &mut atb
    )
    .is_err());
    assert!(accumulate_normal_equations(
        &kv,
        &params,
        &pos,
        2,
        1.0,
        Some((&vel[1..], 1, 1.0)),
        &mut ata,
        &mut atb
    )
    .is_err());
    assert!(
        accumulate_normal_equations(&kv, &params, &pos, 2, -1.0, None, &mut ata, &mut atb).is_err()
    );
    assert!(accumulate_normal_equations(
        &kv,
        &params,
        &pos,
        2,
        1.0,
        Some((&vel, 0, 1.0)),
        &mut ata,
        &mut atb
    )
    .is_err());
    assert_eq!(ata, before_a);
    assert_eq!(atb, before_b);
    let coef = solve_normal_equations(ata, &atb, 2).expect("SPD");
    assert!(max_abs_diff(&coef, s.coefficients()) < 1e-9);

    // Summing blocks: Σ w_i A_i and Σ w_i b_i equals accumulating with weights w_i.
    let mut a1 = BandedSpd::new(nb, 5);
    let mut b1 = vec![0.0; nb * 2];
    accumulate_normal_equations(&kv, &params, &pos, 2, 1.0, None, &mut a1, &mut b1).expect("valid");
    let mut a2 = BandedSpd::new(nb, 5);
    let mut b2 = vec![0.0; nb * 2];
    accumulate_normal_equations(&kv, &params, &pos, 2, 0.25, None, &mut a2, &mut b2)
        .expect("valid");
    let mut sum = BandedSpd::new(nb, 5);
    sum.add_scaled(&a1, 0.25).expect("same shape");
    assert!(max_abs_diff(sum.as_slice(), a2.as_slice()) < 1e-12);
    assert!(sum.add_scaled(&BandedSpd::new(nb, 4), 1.0).is_err());
    assert!(sum.add_scaled(&BandedSpd::new(nb + 1, 5), 1.0).is_err());
    // A normal matrix with a too-narrow band is rejected.
    let mut narrow = BandedSpd::new(nb, 4);
    assert!(matches!(
        accumulate_normal_equations(&kv, &params, &pos, 2, 1.0, None, &mut narrow, &mut b1),
        Err(Error::DimensionMismatch { .. })
    ));
}

// ---------------------------------------------------------------------------------
// Band Cholesky
// ---------------------------------------------------------------------------------

/// A random symmetric, strictly diagonally dominant (hence SPD) banded matrix.
fn random_spd(n: usize, bw: usize, seed: u64) -> BandedSpd {
    let mut x = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let mut a = BandedSpd::new(n, bw);
    let mut row_sums = vec![0.0; n];
    for i in 0..n {
        for j in i.saturating_sub(bw)..i {
            let v = next();
            a.add(i, j, v);
            row_sums[i] += v.abs();
            row_sums[j] += v.abs();
        }
    }
    for (i, s) in row_sums.iter().enumerate() {
        a.add(i, i, s + 0.1 + next().abs());
    }
    a
}

proptest! {
    /// The band Cholesky factor equals nalgebra's dense one, and solves with several
    /// right-hand sides (column-major and row-major) agree with the dense solve.
    #[test]
    fn band_cholesky_matches_dense(n in 1usize..=60, bw in 0usize..=6, ncols in 1usize..=4, seed in 0u64..10_000) {
        let a = random_spd(n, bw, seed);
        let dense = a.to_dense();
        prop_assert_eq!(&dense, &dense.transpose());
        for i in 0..n {
            for j in 0..n {
                if i.abs_diff(j) > bw {
                    prop_assert_eq!(dense[(i, j)], 0.0);
                }
            }
        }
        let chol = a.cholesky().expect("diagonally dominant");
        let dchol = dense.clone().cholesky().expect("dense SPD");
        let l = chol.l_dense();
        prop_assert!((l.clone() - dchol.l()).abs().max() < 1e-12);
        prop_assert!((&l * l.transpose() - &dense).abs().max() < 1e-12 * dense.abs().max());
        prop_assert!((chol.ln_det() - dense.determinant().ln()).abs() < 1e-9 * (1.0 + chol.ln_det().abs()));

        let rhs = DMatrix::from_fn(n, ncols, |i, c| ((i * 7 + c * 3) as f64).sin());
        let want = dchol.solve(&rhs);
        // Column-major: nalgebra's own storage order.
        let mut cm: Vec<f64> = rhs.as_slice().to_vec();
        chol.solve_in_place(&mut cm, ncols).expect("sizes agree");
        let got = DMatrix::from_column_slice(n, ncols, &cm);
        prop_assert!((&got - &want).abs().max() < 1e-10);
        // Row-major.
        let mut rm: Vec<f64> = (0..n).flat_map(|i| (0..ncols).map(move |c| (i, c)))
            .map(|(i, c)| rhs[(i, c)]).collect();
        chol.solve_rows_in_place(&mut rm, ncols).expect("sizes agree");
        let got = DMatrix::from_row_slice(n, ncols, &rm);
        prop_assert!((&got - &want).abs().max() < 1e-10);

        // The product agrees with the dense one.
        let x: Vec<f64> = (0..n).map(|i| (i as f64).cos()).collect();
        let mut y = vec![0.0; n];
        a.mul_vec_into(&x, &mut y).expect("sizes agree");
        let yd = &dense * nalgebra::DVector::from_column_slice(&x);
        prop_assert!(max_abs_diff(&y, yd.as_slice()) < 1e-12);

        // Refactoring into a reused workspace gives the same factor.
        let mut ws = BandedCholesky::workspace(n, bw);
        prop_assert!(!ws.is_factored());
        ws.factor_from(&a).expect("SPD");
        prop_assert_eq!(&ws, &chol);
    }
}

#[test]
fn non_positive_definite_is_singular() {
    // [[1, 2], [2, 1]] has eigenvalues 3 and −1: the second pivot is 1 − 4 = −3.
    let mut a = BandedSpd::new(2, 1);
    a.add(0, 0, 1.0);
    a.add(1, 1, 1.0);
    a.add(1, 0, 2.0);
    match a.cholesky() {
        Err(Error::Singular { reason }) => {
            assert!(reason.contains("pivot 1"), "{reason}");
            assert!(reason.contains("-3e0"), "{reason}");
        }
        other => panic!("expected Singular, got {other:?}"),
    }
    // A failed refactorisation leaves a workspace that refuses to solve.
    let mut ws = random_spd(2, 1, 1).cholesky().expect("SPD");
    assert!(ws.factor_from(&a).is_err());
    assert!(!ws.is_factored());
    let mut rhs = [1.0, 1.0];
    assert!(ws.solve_in_place(&mut rhs, 1).is_err());
    // Semidefinite (rank one) and non-finite matrices are singular too.
    let mut r1 = BandedSpd::new(3, 2);
    r1.add_outer(0, &[1.0, 2.0, 3.0], 1.0).expect("fits");
    assert!(matches!(r1.cholesky(), Err(Error::Singular { .. })));
    let mut nan = random_spd(4, 1, 2);
    nan.add(2, 1, f64::NAN);
    assert!(matches!(nan.cholesky(), Err(Error::Singular { .. })));
    // The ridge makes it definite.
    r1.add_diagonal(1e-3);
    assert!(r1.cholesky().is_ok());
}

#[test]
fn banded_shape_checks() {
    let mut a = BandedSpd::new(4, 1);
    assert!(a.add_outer(0, &[1.0, 2.0, 3.0], 1.0).is_err());
    assert!(a.add_outer(3, &[1.0, 2.0], 1.0).is_err());
    assert!(a.add_outer(usize::MAX, &[1.0], 1.0).is_err());
    assert_eq!(a, BandedSpd::new(4, 1));
    a.add_outer(2, &[1.0, 2.0], 2.0).expect("fits");
    assert_eq!(a.get(3, 2), 4.0);
    assert_eq!(a.get(2, 3), 4.0);
    assert_eq!(a.get(3, 3), 8.0);
    a.scale(0.5);
    assert_eq!(a.get(3, 3), 4.0);
    a.clear();
    assert_eq!(a, BandedSpd::new(4, 1));
    assert!(BandedSpd::try_new(usize::MAX, 1).is_err());
    let chol = random_spd(4, 1, 3).cholesky().expect("SPD");
    let mut rhs = vec![0.0; 7];
    assert!(matches!(
        chol.solve_in_place(&mut rhs, 2),
        Err(Error::DimensionMismatch { .. })
    ));
    assert!(chol.solve_rows_in_place(&mut rhs, 2).is_err());
    assert!(a.mul_vec_into(&[0.0; 3], &mut [0.0; 4]).is_err());
    // An empty matrix factors and solves trivially.
    let e = BandedSpd::new(0, 3).cholesky().expect("empty");
    assert!(e.solve_in_place(&mut [], 3).is_ok());
}
