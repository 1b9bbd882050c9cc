//! Scoring of recognised action sequences (paper 07 §IV-C): the recognised sequence is
//! aligned to the true one by Needleman-Wunsch with gap 1 and dissimilarity
//! `Sᵢⱼ = 1` for `i ≠ j`, 0 for `i = j` (`oac_core::align::NwParams::paper07`), which
//! counts insertions, deletions and misclassifications; from them
//!
//! ```text
//! precision P = correct / |recognised|,   recall R = correct / |true|,   F1 = 2PR / (P + R)
//! ```
//!
//! Over a test set the counts are summed first (micro average, as chunk F1 is computed
//! by Sha & Pereira 2003, the paper's ref. 29).

use crate::error::{Error, Result};
use oac_core::align::{needleman_wunsch_eq, NwParams};
use serde::{Deserialize, Serialize};

/// Alignment counts of one or more recognised sequences.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AlignmentCounts {
    /// Correctly recognised actions (aligned and equal).
    pub correct: usize,
    /// Misclassifications (aligned, different).
    pub misclassified: usize,
    /// Insertions: recognised actions aligned to nothing.
    pub insertions: usize,
    /// Deletions: true actions aligned to nothing.
    pub deletions: usize,
}

impl AlignmentCounts {
    /// Number of true actions.
    pub fn n_true(&self) -> usize {
        self.correct + self.misclassified + self.deletions
    }

    /// Number of recognised actions.
    pub fn n_recognised(&self) -> usize {
        self.correct + self.misclassified + self.insertions
    }

    /// `correct / recognised` (0 when nothing was recognised).
    pub fn precision(&self) -> f64 {
        ratio(self.correct, self.n_recognised())
    }

    /// `correct / true` (0 when there is nothing to recognise).
    pub fn recall(&self) -> f64 {
        ratio(self.correct, self.n_true())
    }

    /// `2PR / (P + R)` (0 when both are 0).
    pub fn f1(&self) -> f64 {
        let (p, r) = (self.precision(), self.recall());
        if p + r > 0.0 {
            2.0 * p * r / (p + r)
        } else {
            0.0
        }
    }

    /// Adds another set of counts.
    pub fn add(&mut self, other: &AlignmentCounts) {
        self.correct += other.correct;
        self.misclassified += other.misclassified;
        self.insertions += other.insertions;
        self.deletions += other.deletions;
    }
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// Aligns `recognised` to `truth` (paper 07's Needleman-Wunsch setting) and counts.
/// Either may be empty (all deletions or all insertions).
pub fn score_sequence<T: PartialEq>(truth: &[T], recognised: &[T]) -> Result<AlignmentCounts> {
    let al = needleman_wunsch_eq(truth, recognised, &NwParams::paper07())?;
    Ok(AlignmentCounts {
        correct: al.matches,
        misclassified: al.substitutions,
        insertions: al.insertions,
        deletions: al.deletions,
    })
}

/// Summed counts over pairs `(truth, recognised)`.
pub fn score_all<T: PartialEq>(pairs: &[(Vec<T>, Vec<T>)]) -> Result<AlignmentCounts> {
    if pairs.is_empty() {
        return Err(Error::Empty {
            what: "scored sequences",
        });
    }
    let mut total = AlignmentCounts::default();
    for (t, r) in pairs {
        total.add(&score_sequence(t, r)?);
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Paper 07 Fig. 5-like example, counted by hand: truth g r pf ps, recognised
    /// g pf pf m ps: g=g, r→pf misclassified, pf=pf, inserted m, ps=ps.
    #[test]
    fn hand_counted_alignment() {
        let truth = ["g", "r", "pf", "ps"];
        let rec = ["g", "pf", "pf", "m", "ps"];
        let c = score_sequence(&truth, &rec).unwrap();
        assert_eq!(c.correct + c.misclassified + c.insertions + c.deletions, 5);
        assert_eq!(c.n_true(), 4);
        assert_eq!(c.n_recognised(), 5);
        // Edit distance 2: one substitution and one insertion (or equivalent).
        assert_eq!(c.misclassified + c.insertions + c.deletions, 2);
        assert_eq!(c.correct, 3);
        assert!((c.precision() - 0.6).abs() < 1e-12);
        assert!((c.recall() - 0.75).abs() < 1e-12);
        assert!((c.f1() - 2.0 * 0.6 * 0.75 / 1.35).abs() < 1e-12);
    }

    #[test]
    fn empty_sides_and_sums() {
        let c = score_sequence::<u8>(&[], &[1, 2]).unwrap();
        assert_eq!((c.insertions, c.f1()), (2, 0.0));
        let c = score_sequence::<u8>(&[1, 2], &[]).unwrap();
        assert_eq!(c.deletions, 2);
        let total = score_all(&[(vec![1, 2], vec![1, 2]), (vec![3], vec![4])]).unwrap();
        assert_eq!((total.correct, total.misclassified), (2, 1));
        assert!(score_all::<u8>(&[]).is_err());
    }
}
