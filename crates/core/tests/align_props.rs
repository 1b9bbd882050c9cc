//! Property tests of `oac_core::align`: DTW and Needleman–Wunsch invariants, and
//! comparisons with brute-force enumeration on tiny inputs.

use approx::assert_relative_eq;
use nalgebra::DMatrix;
use oac_core::align::{needleman_wunsch_by, needleman_wunsch_eq, needleman_wunsch_matrix};
use oac_core::{
    needleman_wunsch, Dtw, DtwPath, DtwStep, Error, NwAlignment, NwOp, NwParams, StepPattern,
};
use proptest::prelude::*;

// ---------------------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------------------

/// A cost grid `n × m` with entries from a small set (so that ties are frequent) or
/// continuous, as a row-major `Vec`.
fn grid(max_n: usize, max_m: usize) -> impl Strategy<Value = (usize, usize, Vec<f64>)> {
    (1..=max_n, 1..=max_m).prop_flat_map(|(n, m)| {
        let discrete = prop::collection::vec((0u8..4).prop_map(f64::from), n * m).boxed();
        let continuous = prop::collection::vec(0.0..10.0f64, n * m).boxed();
        (Just(n), Just(m), prop_oneof![discrete, continuous])
    })
}

/// One of the built-in patterns or a random one (steps up to 2 × 2, weights in [0, 3),
/// possibly unable to reach the end).
fn pattern() -> impl Strategy<Value = StepPattern> {
    let step = (0usize..=2, 0usize..=2, 0.0..3.0f64)
        .prop_filter("(0, 0) is not a step", |&(di, dj, _)| di + dj > 0)
        .prop_map(|(di, dj, w)| DtwStep::new(di, dj, w));
    let random = prop::collection::vec(step, 1..=4)
        .prop_map(|steps| StepPattern::new(steps).expect("strategy builds valid steps"));
    prop_oneof![
        Just(StepPattern::symmetric()),
        Just(StepPattern::paper06()),
        random,
    ]
}

fn band() -> impl Strategy<Value = Option<usize>> {
    prop_oneof![Just(None), (0usize..4).prop_map(Some)]
}

// ---------------------------------------------------------------------------------------
// DTW helpers
// ---------------------------------------------------------------------------------------

/// Cost of a given path under a pattern, summed in path order as the DP does; `None`
/// if a step of the path is not in the pattern. Repeated `(di, dj)` use the lowest
/// weight (costs are >= 0, so that is what the optimum takes).
fn path_cost(
    pattern: &StepPattern,
    c: &dyn Fn(usize, usize) -> f64,
    path: &[(usize, usize)],
) -> Option<f64> {
    let (i0, j0) = *path.first()?;
    let mut total = c(i0, j0);
    for w in path.windows(2) {
        let (di, dj) = (w[1].0.checked_sub(w[0].0)?, w[1].1.checked_sub(w[0].1)?);
        let weight = pattern
            .steps()
            .iter()
            .filter(|s| (s.di, s.dj) == (di, dj))
            .map(|s| s.weight)
            .min_by(f64::total_cmp)?;
        total += weight * c(w[1].0, w[1].1);
    }
    Some(total)
}

/// Minimum accumulated cost over every admissible path, by exhaustive enumeration.
fn brute_force_dtw(dtw: &Dtw, n: usize, m: usize, c: &dyn Fn(usize, usize) -> f64) -> Option<f64> {
    fn walk(
        dtw: &Dtw,
        n: usize,
        m: usize,
        c: &dyn Fn(usize, usize) -> f64,
        (i, j): (usize, usize),
        acc: f64,
        best: &mut Option<f64>,
    ) {
        if (i, j) == (n - 1, m - 1) {
            if best.is_none_or(|b| acc < b) {
                *best = Some(acc);
            }
            return;
        }
        for s in dtw.pattern().steps() {
            let (ni, nj) = (i + s.di, j + s.dj);
            if dtw.in_band(n, m, ni, nj) {
                walk(dtw, n, m, c, (ni, nj), acc + s.weight * c(ni, nj), best);
            }
        }
    }
    let mut best = None;
    walk(dtw, n, m, c, (0, 0), c(0, 0), &mut best);
    best
}

fn check_path_shape(dtw: &Dtw, n: usize, m: usize, p: &DtwPath) {
    assert_eq!(p.path.first(), Some(&(0, 0)));
    assert_eq!(p.path.last(), Some(&(n - 1, m - 1)));
    for &(i, j) in &p.path {
        assert!(dtw.in_band(n, m, i, j), "cell ({i}, {j}) outside the band");
    }
    for w in p.path.windows(2) {
        assert!(
            w[1].0 >= w[0].0 && w[1].1 >= w[0].1,
            "path not monotone: {:?}",
            p.path
        );
        let (di, dj) = (w[1].0 - w[0].0, w[1].1 - w[0].1);
        assert!(
            dtw.pattern()
                .steps()
                .iter()
                .any(|s| (s.di, s.dj) == (di, dj)),
            "step ({di}, {dj}) not in the pattern"
        );
    }
    // Every step advances at least one sequence: matching (both) and alignment (one)
    // steps partition the path's steps.
    assert_eq!(p.matching_steps() + p.alignment_steps(), p.len() - 1);
}

// ---------------------------------------------------------------------------------------
// DTW properties
// ---------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (a) The path is admissible, made of the pattern's steps, and its cost is the
    /// returned cost; the cost-only variant agrees.
    #[test]
    fn dtw_path_is_valid_and_cost_consistent((n, m, g) in grid(8, 8), pattern in pattern(), band in band()) {
        let c = |i: usize, j: usize| g[i * m + j];
        let mut dtw = Dtw::new(pattern).with_band(band);
        match dtw.align(n, m, c) {
            Ok(p) => {
                check_path_shape(&dtw, n, m, &p);
                let recomputed = path_cost(dtw.pattern(), &c, &p.path).expect("path made of pattern steps");
                prop_assert_eq!(recomputed, p.cost);
                prop_assert_eq!(dtw.align_cost_only(n, m, c).expect("same problem"), p.cost);
                prop_assert!(p.cost >= 0.0);
            }
            Err(Error::NoPath { .. }) => {
                let r = dtw.align_cost_only(n, m, c);
                prop_assert!(matches!(r, Err(Error::NoPath { .. })), "cost-only gave {:?}", r);
            }
            Err(e) => return Err(TestCaseError::fail(format!("unexpected error {e}"))),
        }
    }

    /// The DP optimum equals the minimum over all admissible paths (exhaustive for
    /// n, m <= 4), including "no path" when there is none.
    #[test]
    fn dtw_matches_brute_force((n, m, g) in grid(4, 4), pattern in pattern(), band in band()) {
        let c = |i: usize, j: usize| g[i * m + j];
        let mut dtw = Dtw::new(pattern).with_band(band);
        let brute = brute_force_dtw(&dtw, n, m, &c);
        match (dtw.align(n, m, c), brute) {
            (Ok(p), Some(b)) => assert_relative_eq!(p.cost, b, epsilon = 1e-12, max_relative = 1e-12),
            (Err(Error::NoPath { .. }), None) => {}
            (got, b) => return Err(TestCaseError::fail(format!("dp {got:?} vs brute force {b:?}"))),
        }
    }

    /// (b) A sequence aligned with itself under |x - y| costs 0 along the diagonal
    /// (ties prefer the diagonal step), for both built-in patterns and any band.
    #[test]
    fn dtw_self_alignment_is_diagonal(
        x in prop::collection::vec(prop_oneof![(0u8..3).prop_map(f64::from), -5.0..5.0f64], 1..20),
        paper in any::<bool>(),
        band in band(),
    ) {
        let pattern = if paper { StepPattern::paper06() } else { StepPattern::symmetric() };
        let mut dtw = Dtw::new(pattern).with_band(band);
        let p = dtw.align_sequences(&x, &x, |a, b| (a - b).abs()).expect("diagonal is admissible");
        prop_assert_eq!(p.cost, 0.0);
        let diagonal: Vec<_> = (0..x.len()).map(|i| (i, i)).collect();
        prop_assert_eq!(p.path, diagonal);
    }

    /// (c) The optimum is no worse than the "diagonal, then straight" path or a random
    /// monotone unit-step path.
    #[test]
    fn dtw_beats_fixed_paths(
        (n, m, g) in grid(10, 10),
        paper in any::<bool>(),
        choices in prop::collection::vec(0u8..3, 20),
    ) {
        let c = |i: usize, j: usize| g[i * m + j];
        let pattern = if paper { StepPattern::paper06() } else { StepPattern::symmetric() };
        let mut dtw = Dtw::new(pattern);
        let best = dtw.align(n, m, c).expect("unit steps reach every cell").cost;

        let k = n.min(m) - 1;
        let mut fixed: Vec<_> = (0..=k).map(|d| (d, d)).collect();
        fixed.extend((k + 1..n).map(|i| (i, k)));
        fixed.extend((k + 1..m).map(|j| (k, j)));
        let fixed_cost = path_cost(dtw.pattern(), &c, &fixed).expect("unit steps");
        prop_assert!(best <= fixed_cost, "{best} > {fixed_cost}");

        let (mut i, mut j) = (0, 0);
        let mut random = vec![(0, 0)];
        let mut it = choices.iter().cycle();
        while (i, j) != (n - 1, m - 1) {
            let choice = if i == n - 1 { 2 } else if j == m - 1 { 1 } else { *it.next().expect("cycle") };
            match choice { 0 => { i += 1; j += 1; } 1 => i += 1, _ => j += 1 }
            random.push((i, j));
        }
        let random_cost = path_cost(dtw.pattern(), &c, &random).expect("unit steps");
        prop_assert!(best <= random_cost, "{best} > {random_cost}");
    }

    /// (d) Widening the band never increases the cost (and never loses the path).
    #[test]
    fn dtw_wider_band_is_no_worse((n, m, g) in grid(9, 9), pattern in pattern(), b1 in 0usize..5, extra in 0usize..4) {
        let c = |i: usize, j: usize| g[i * m + j];
        let mut dtw = Dtw::new(pattern);
        let mut costs = Vec::new();
        for band in [Some(b1), Some(b1 + extra), None] {
            dtw.set_band(band);
            costs.push(dtw.align_cost_only(n, m, c).ok());
        }
        for w in costs.windows(2) {
            if let Some(narrow) = w[0] {
                let wide = w[1].expect("a wider band keeps every path");
                prop_assert!(wide <= narrow, "{wide} > {narrow}");
            }
        }
    }

    /// Reusing one engine across problems of varying sizes gives the results of fresh
    /// engines (the buffers hold no stale state).
    #[test]
    fn dtw_reuse_matches_fresh(problems in prop::collection::vec((grid(7, 7), band()), 1..6), paper in any::<bool>()) {
        let pattern = if paper { StepPattern::paper06() } else { StepPattern::symmetric() };
        let mut reused = Dtw::new(pattern.clone());
        for ((n, m, g), band) in problems {
            let c = |i: usize, j: usize| g[i * m + j];
            reused.set_band(band);
            let mut fresh = Dtw::new(pattern.clone()).with_band(band);
            let a = reused.align(n, m, c).map_err(|e| e.to_string());
            let b = fresh.align(n, m, c).map_err(|e| e.to_string());
            prop_assert_eq!(a, b);
        }
    }

    /// A NaN anywhere inside the band is reported with its flat index.
    #[test]
    fn dtw_reports_nan((n, m, g) in grid(6, 6), at in any::<prop::sample::Index>(), band in band()) {
        let dtw_probe = Dtw::default().with_band(band);
        let cells: Vec<usize> = (0..n * m).filter(|&k| dtw_probe.in_band(n, m, k / m, k % m)).collect();
        let bad = cells[at.index(cells.len())];
        let mut dtw = dtw_probe;
        let r = dtw.align(n, m, |i, j| if i * m + j == bad { f64::NAN } else { g[i * m + j] });
        match r {
            Err(Error::NonFinite { index, value, .. }) => {
                prop_assert_eq!(index, bad);
                prop_assert!(value.is_nan());
            }
            // Every in-band cell is evaluated before reachability of the end is
            // judged, so even an unreachable end reports the NaN.
            other => return Err(TestCaseError::fail(format!("expected NonFinite, got {other:?}"))),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Needleman–Wunsch helpers and properties
// ---------------------------------------------------------------------------------------

fn seq(max_len: usize) -> impl Strategy<Value = Vec<u8>> {
    prop::collection::vec(0u8..3, 0..=max_len)
}

fn params() -> impl Strategy<Value = NwParams> {
    prop_oneof![
        Just(NwParams::paper07()),
        Just(NwParams::new(1.0, 1.0, -1.0)),
        (0.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(g, h, x)| NwParams::new(g, h, x)),
    ]
}

/// Checks the structural invariants of an alignment and recomputes its score.
fn check_alignment(
    a: &[u8],
    b: &[u8],
    sim: &dyn Fn(u8, u8) -> f64,
    gap: f64,
    al: &NwAlignment,
) -> Result<(), TestCaseError> {
    let ai: Vec<usize> = al.ops.iter().filter_map(NwOp::a).collect();
    let bi: Vec<usize> = al.ops.iter().filter_map(NwOp::b).collect();
    prop_assert_eq!(ai, (0..a.len()).collect::<Vec<_>>());
    prop_assert_eq!(bi, (0..b.len()).collect::<Vec<_>>());
    let (mut m, mut s, mut d, mut ins) = (0, 0, 0, 0);
    let mut score = 0.0;
    for op in &al.ops {
        match *op {
            NwOp::Match { a: i, b: j } => {
                prop_assert_eq!(a[i], b[j]);
                m += 1;
                score += sim(a[i], b[j]);
            }
            NwOp::Substitution { a: i, b: j } => {
                prop_assert_ne!(a[i], b[j]);
                s += 1;
                score += sim(a[i], b[j]);
            }
            NwOp::Deletion { .. } => {
                d += 1;
                score -= gap;
            }
            NwOp::Insertion { .. } => {
                ins += 1;
                score -= gap;
            }
        }
    }
    prop_assert_eq!(
        (m, s, d, ins),
        (al.matches, al.substitutions, al.deletions, al.insertions)
    );
    prop_assert_eq!(al.matches + al.substitutions + al.deletions, a.len());
    prop_assert_eq!(al.matches + al.substitutions + al.insertions, b.len());
    prop_assert_eq!(al.reference_len(), a.len());
    prop_assert_eq!(al.recognised_len(), b.len());
    prop_assert_eq!(score, al.score);
    Ok(())
}

/// Best score over every global alignment, by exhaustive recursion.
fn brute_force_nw(a: &[u8], b: &[u8], sim: &dyn Fn(u8, u8) -> f64, gap: f64) -> f64 {
    match (a.split_first(), b.split_first()) {
        (None, _) => -gap * b.len() as f64,
        (_, None) => -gap * a.len() as f64,
        (Some((&x, ra)), Some((&y, rb))) => {
            let pair = sim(x, y) + brute_force_nw(ra, rb, sim, gap);
            let del = -gap + brute_force_nw(ra, b, sim, gap);
            let ins = -gap + brute_force_nw(a, rb, sim, gap);
            pair.max(del).max(ins)
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// (e) Ops cover each index of a and b once, in order; the counts add up; the score
    /// recomputed from the ops is the returned score; it equals the brute-force optimum.
    #[test]
    fn nw_invariants_and_optimality(a in seq(5), b in seq(5), p in params()) {
        let sim = |x: u8, y: u8| if x == y { p.match_score } else { p.mismatch_score };
        let al = needleman_wunsch_eq(&a, &b, &p).expect("valid params");
        check_alignment(&a, &b, &sim, p.gap, &al)?;
        let brute = brute_force_nw(&a, &b, &sim, p.gap);
        assert_relative_eq!(al.score, brute, epsilon = 1e-12, max_relative = 1e-12);
    }

    /// The same with an arbitrary (asymmetric) similarity matrix over the alphabet,
    /// through the callback and the matrix forms.
    #[test]
    fn nw_similarity_matrix(a in seq(5), b in seq(5), s in prop::collection::vec(-2.0..2.0f64, 9), gap in 0.0..2.0f64) {
        let mat = DMatrix::from_row_slice(3, 3, &s);
        let sim = |x: u8, y: u8| mat[(usize::from(x), usize::from(y))];
        let p = NwParams::new(gap, 0.0, 0.0);
        let al = needleman_wunsch(&a, &b, |&x, &y| sim(x, y), &p).expect("finite similarities");
        check_alignment(&a, &b, &sim, gap, &al)?;
        assert_relative_eq!(al.score, brute_force_nw(&a, &b, &sim, gap), epsilon = 1e-12, max_relative = 1e-12);
        let ai: Vec<usize> = a.iter().map(|&x| usize::from(x)).collect();
        let bi: Vec<usize> = b.iter().map(|&x| usize::from(x)).collect();
        let al2 = needleman_wunsch_matrix(&ai, &bi, &mat, &p).expect("symbols index the matrix");
        prop_assert_eq!(al2, al);
    }

    /// A sequence aligned with itself has no errors whenever gaps cost something and a
    /// match is worth at least 0 and at least a mismatch.
    #[test]
    fn nw_self_alignment_has_no_errors(a in seq(12), gap in 0.01..2.0f64, hit in 0.0..2.0f64, miss_below in 0.0..2.0f64) {
        let p = NwParams::new(gap, hit, hit - miss_below);
        let al = needleman_wunsch_eq(&a, &a, &p).expect("valid params");
        prop_assert_eq!(al.errors(), 0);
        prop_assert_eq!(al.matches, a.len());
        if !a.is_empty() {
            prop_assert_eq!(al.error_rate(), Some(0.0));
            prop_assert_eq!(al.f1(), Some(1.0));
        }
    }

    /// With paper 07's parameters the score is minus the number of errors, which is the
    /// Levenshtein distance; it is symmetric in a and b, with insertions and deletions
    /// swapped.
    #[test]
    fn nw_paper07_is_edit_distance(a in seq(8), b in seq(8)) {
        let p = NwParams::paper07();
        let ab = needleman_wunsch_eq(&a, &b, &p).expect("valid params");
        let ba = needleman_wunsch_eq(&b, &a, &p).expect("valid params");
        prop_assert_eq!(ab.score, -(ab.errors() as f64));
        prop_assert_eq!(ab.score, ba.score);
        prop_assert_eq!(ab.errors(), levenshtein(&a, &b));
        if let Some(r) = ab.error_rate() {
            prop_assert_eq!(r, ab.errors() as f64 / a.len() as f64);
        }
    }

    /// The general form with different element types and a custom "same" predicate.
    #[test]
    fn nw_by_with_mixed_types(a in seq(6), b in seq(6)) {
        let bf: Vec<f64> = b.iter().map(|&x| f64::from(x)).collect();
        let al = needleman_wunsch_by(
            &a,
            &bf,
            |&x, &y| if f64::from(x) == y { 0.0 } else { -1.0 },
            |&x, &y| f64::from(x) == y,
            &NwParams::paper07(),
        )
        .expect("valid params");
        let reference = needleman_wunsch_eq(&a, &b, &NwParams::paper07()).expect("valid params");
        prop_assert_eq!(al, reference);
    }
}

/// Classic two-row Levenshtein distance, independent of the NW code.
fn levenshtein(a: &[u8], b: &[u8]) -> usize {
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, x) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, y) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(x != y))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

#[test]
fn huge_grids_are_errors_not_allocation_panics() {
    let mut dtw = Dtw::new(StepPattern::symmetric());
    assert!(dtw.align(1 << 31, 1 << 31, |_, _| 0.0).is_err());
    assert!(dtw.align_cost_only(usize::MAX, 2, |_, _| 0.0).is_err());
    // The engine still works afterwards.
    assert_eq!(dtw.align(2, 2, |i, j| (i + j) as f64).unwrap().cost, 2.0);
}
