//! Where and why the DTW matcher goes wrong on one sequence (paper 06, Fig. 2's
//! ambiguity): for every hand link, the contour points that have a true partner in the
//! other view and how many of them DTW (tracked start), DTW from a true start pair and
//! the affine ICP match wrongly, with the mean image offset (px along the epipolar
//! line) of DTW's wrong matches from the true partner. Then the tracked DTW's match
//! rate under variants of the settings (contour points, symmetric cost, alignment
//! weight, the doubled variant), to show whether any of them removes the ambiguity.
//!
//! Run with `cargo run --release -p contour-dtw --example ambiguity -- pushing`
//! (or `waving`, `moving`, `rotating`; default `pushing`).

use contour_dtw::affine_icp::{AffineIcp, AffineIcpParams};
use contour_dtw::dtw_match::{
    ContourMatcher, ContourTracker, CyclicMode, DtwMatchParams, StartPair,
};
use contour_dtw::epipolar::{Epipolar, EpipolarCost};
use contour_dtw::eval::{prepare, true_partners, true_start_pair, EvalConfig, Prepared, SEED};
use contour_dtw::sim::Sequence;
use contour_dtw::sim::{Generator, SequenceKind};
use oac_core::StepPattern;
use std::collections::BTreeMap;

/// Per link: matchable points, wrong matches of DTW / DTW from a true start / ICP, and
/// the summed horizontal offset (px) of DTW's wrong matches from the true partner.
#[derive(Default)]
struct Tally {
    matchable: usize,
    wrong: [usize; 3],
    offset_px: f64,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let name = std::env::args().nth(1).unwrap_or_else(|| "pushing".into());
    let (k, kind) = SequenceKind::ALL
        .iter()
        .copied()
        .enumerate()
        .find(|(_, s)| s.name() == name)
        .ok_or_else(|| format!("unknown sequence {name:?}"))?;
    let config = EvalConfig::new(false);
    let mut generator = Generator::new(config.generator.clone())?;
    // The same sequence as `cargo xtask eval romero2008`.
    let seq = generator.sequence(kind, SEED + k as u64)?;
    let links: Vec<String> = generator
        .model(kind)
        .links()
        .iter()
        .map(|l| l.name.clone())
        .collect();
    let epipolar = Epipolar::from_rig(&seq.rig);
    let mut tracker = ContourTracker::new(DtwMatchParams::default());
    let mut matcher = ContourMatcher::new(DtwMatchParams::default());
    let mut icp = AffineIcp::new(AffineIcpParams::default())?;
    let tol = config.match_tolerance_m;
    let mut tally: BTreeMap<usize, Tally> = BTreeMap::new();
    for frame in &seq.frames {
        let left = prepare(&frame.left, config.contour_points)?;
        let right = prepare(&frame.right, config.contour_points)?;
        let partner = true_partners(&left, &right, tol);
        let tracked = tracker.track(&epipolar, &left.contour, &right.contour)?;
        let (i0, j0) = true_start_pair(&left, &right);
        let oracle = matcher.match_contours(
            &epipolar,
            &left.contour,
            &right.contour,
            StartPair::Given(i0, j0),
        )?;
        let aligned = icp.align(left.contour.points(), right.contour.points())?;
        let icp_pairs: Vec<(usize, usize)> = aligned.matches.iter().copied().enumerate().collect();
        for (i, _) in partner.iter().enumerate().filter(|(_, &p)| p) {
            tally.entry(left.link[i]).or_default().matchable += 1;
        }
        for (method, pairs) in [&tracked.pairs, &oracle.pairs, &icp_pairs]
            .iter()
            .enumerate()
        {
            for &(i, j) in pairs.iter() {
                if partner[i] && !correct(&left, &right, i, j, tol) {
                    let t = tally.entry(left.link[i]).or_default();
                    t.wrong[method] += 1;
                    if method == 0 {
                        t.offset_px += offset_px(&left, &right, i, j);
                    }
                }
            }
        }
    }
    println!(
        "{name}: {} frames, contours of {} points, a match is correct within {} cm",
        seq.frames.len(),
        config.contour_points,
        100.0 * tol
    );
    println!(
        "{:<18} {:>9} {:>11} {:>16} {:>10} {:>16}",
        "link", "matchable", "DTW wrong", "true-start wrong", "ICP wrong", "DTW offset px"
    );
    let mut total = Tally::default();
    for (link, t) in &tally {
        let name = links.get(*link).map_or("?", String::as_str);
        println!(
            "{name:<18} {:>9} {:>11} {:>16} {:>10} {:>16.1}",
            t.matchable,
            t.wrong[0],
            t.wrong[1],
            t.wrong[2],
            t.offset_px / t.wrong[0].max(1) as f64
        );
        total.matchable += t.matchable;
        for m in 0..3 {
            total.wrong[m] += t.wrong[m];
        }
    }
    println!(
        "{:<18} {:>9} {:>11} {:>16} {:>10}",
        "all", total.matchable, total.wrong[0], total.wrong[1], total.wrong[2]
    );
    println!("\ntracked DTW under other settings:");
    let default = DtwMatchParams::default();
    let variants: Vec<(&str, usize, DtwMatchParams)> = vec![
        ("default (300 points)", 300, default.clone()),
        ("150 points", 150, default.clone()),
        ("600 points", 600, default.clone()),
        (
            "symmetric epipolar cost",
            300,
            DtwMatchParams {
                cost: EpipolarCost::Symmetric,
                ..default.clone()
            },
        ),
        (
            "alignment weight 1.2",
            300,
            DtwMatchParams {
                pattern: StepPattern::unit(1.0, 1.2)?,
                ..default.clone()
            },
        ),
        (
            "alignment weight 2",
            300,
            DtwMatchParams {
                pattern: StepPattern::unit(1.0, 2.0)?,
                ..default.clone()
            },
        ),
        (
            "doubled contour",
            300,
            DtwMatchParams {
                cyclic: CyclicMode::Doubled,
                ..default.clone()
            },
        ),
    ];
    for (label, points, params) in variants {
        let rate = tracked_rate(&seq, &epipolar, points, params, tol)?;
        println!("{label:<26} match rate {:.1} %", 100.0 * rate);
    }
    Ok(())
}

/// The match rate of the tracked DTW with the given settings over the sequence.
fn tracked_rate(
    seq: &Sequence,
    epipolar: &Epipolar,
    points: usize,
    params: DtwMatchParams,
    tol: f64,
) -> Result<f64, contour_dtw::Error> {
    let mut tracker = ContourTracker::new(params);
    let (mut correct_pairs, mut matchable) = (0, 0);
    for frame in &seq.frames {
        let left = prepare(&frame.left, points)?;
        let right = prepare(&frame.right, points)?;
        let partner = true_partners(&left, &right, tol);
        let m = tracker.track(epipolar, &left.contour, &right.contour)?;
        matchable += partner.iter().filter(|&&p| p).count();
        correct_pairs += m
            .pairs
            .iter()
            .filter(|&&(i, j)| partner[i] && correct(&left, &right, i, j, tol))
            .count();
    }
    Ok(correct_pairs as f64 / matchable.max(1) as f64)
}

fn correct(left: &Prepared, right: &Prepared, i: usize, j: usize, tol: f64) -> bool {
    (left.truth[i] - right.truth[j]).norm() <= tol
}

/// Signed horizontal image offset (px) of right point `j` from the right point whose
/// true 3-D point is nearest left point `i`'s.
fn offset_px(left: &Prepared, right: &Prepared, i: usize, j: usize) -> f64 {
    let mut best = (f64::INFINITY, j);
    for (k, q) in right.truth.iter().enumerate() {
        let d = (left.truth[i] - q).norm();
        if d < best.0 {
            best = (d, k);
        }
    }
    right.contour.point(j).x - right.contour.point(best.1).x
}
