//! The label sets of paper 07: seven motor primitives, five actions built from them,
//! the two label formats of Table I, and the post-processing of Format 2 output into
//! actions (§III-C.1).
//!
//! Actions as primitive sequences (the composite model of Fig. 4, right; §III-A: "a
//! grasping action is composed of three primitives (approach, grasp and remove), while
//! the rotation is composed of four (approach, grasp, rotate and remove hand)"; §V-A:
//! moving to the side "requires grasping primitive action to occur before the actual
//! side movement"):
//!
//! | action | primitives |
//! |---|---|
//! | `g_` pick up | approach, grasp, remove with object |
//! | `r_` rotate | approach, grasp, rotate, remove |
//! | `pf` push forward | approach, push forward, remove |
//! | `ps` push to the side | approach, push side, remove |
//! | `m_` move to the side | approach, grasp, push side, remove |
//!
//! **Format 2 post-processing.** The paper matches regular expressions on the output
//! label string and substitutes actions, in a fixed order: complete actions first
//! (approach … retreat), then actions without their retreat, then without their
//! approach, finally without either (its example: `54 → r_`, grasp + rotate). The order
//! matters: substituting a shorter pattern first can leave an isolated primitive that
//! then counts as an error. Runs of one label are collapsed first (so `1+5+4+6+`
//! becomes the literal `1546`); every pattern is then a literal over primitive symbols,
//! and a left-to-right scan replaces the longest pattern of the current stage at each
//! position, exactly what the regular expressions with ordered substitution do.
//! Remaining primitives that belong to no pattern are dropped (they are not actions).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The seven motor primitives (the SVM's classes, Format 2 labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Primitive {
    /// Hand moves towards the object.
    Approach,
    /// Fingers close on the object.
    Grasp,
    /// The grasped object turns about the vertical.
    Rotate,
    /// The hand pushes the object away from the body.
    PushForward,
    /// The hand moves the object sideways (pushing it, or carrying it after a grasp).
    PushSide,
    /// The empty hand withdraws.
    Remove,
    /// The hand withdraws holding the object (it is picked up).
    RemoveWithObject,
}

impl Primitive {
    /// All primitives, in class-index order.
    pub const ALL: [Primitive; 7] = [
        Primitive::Approach,
        Primitive::Grasp,
        Primitive::Rotate,
        Primitive::PushForward,
        Primitive::PushSide,
        Primitive::Remove,
        Primitive::RemoveWithObject,
    ];

    /// Class index `0..7`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The primitive of class index `i`.
    pub fn from_index(i: usize) -> Result<Primitive> {
        Primitive::ALL.get(i).copied().ok_or(Error::UnknownLabel {
            label: i.to_string(),
            context: "primitive index (0..7)",
        })
    }

    /// Short name.
    pub fn name(self) -> &'static str {
        match self {
            Primitive::Approach => "approach",
            Primitive::Grasp => "grasp",
            Primitive::Rotate => "rotate",
            Primitive::PushForward => "push_forward",
            Primitive::PushSide => "push_side",
            Primitive::Remove => "remove",
            Primitive::RemoveWithObject => "remove_with_object",
        }
    }
}

/// The five actions (Format 1 labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Action {
    /// `g_`: pick up an object from the table.
    PickUp,
    /// `r_`: rotate an object on the table.
    Rotate,
    /// `pf`: push an object forward.
    PushForward,
    /// `ps`: push an object to the side.
    PushSide,
    /// `m_`: move an object to the side by picking it up.
    MoveSide,
}

impl Action {
    /// All actions, in class-index order (the paper's table order).
    pub const ALL: [Action; 5] = [
        Action::PickUp,
        Action::Rotate,
        Action::PushForward,
        Action::PushSide,
        Action::MoveSide,
    ];

    /// Class index `0..5`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The action of class index `i`.
    pub fn from_index(i: usize) -> Result<Action> {
        Action::ALL.get(i).copied().ok_or(Error::UnknownLabel {
            label: i.to_string(),
            context: "action index (0..5)",
        })
    }

    /// The paper's label (`g_`, `r_`, `pf`, `ps`, `m_`).
    pub fn label(self) -> &'static str {
        match self {
            Action::PickUp => "g_",
            Action::Rotate => "r_",
            Action::PushForward => "pf",
            Action::PushSide => "ps",
            Action::MoveSide => "m_",
        }
    }

    /// The primitives of the complete action, in order (module docs).
    pub fn primitives(self) -> &'static [Primitive] {
        use Primitive as P;
        match self {
            Action::PickUp => &[P::Approach, P::Grasp, P::RemoveWithObject],
            Action::Rotate => &[P::Approach, P::Grasp, P::Rotate, P::Remove],
            Action::PushForward => &[P::Approach, P::PushForward, P::Remove],
            Action::PushSide => &[P::Approach, P::PushSide, P::Remove],
            Action::MoveSide => &[P::Approach, P::Grasp, P::PushSide, P::Remove],
        }
    }

    /// The manipulation part: the primitives between approach and retreat.
    pub fn core(self) -> &'static [Primitive] {
        let p = self.primitives();
        &p[1..p.len() - 1]
    }
}

/// Collapses runs of equal labels (`aaabbc → abc`).
pub fn collapse_runs<T: PartialEq + Copy>(labels: &[T]) -> Vec<T> {
    let mut out: Vec<T> = Vec::with_capacity(labels.len().min(64));
    for &l in labels {
        if out.last() != Some(&l) {
            out.push(l);
        }
    }
    out
}

/// The substitution stages of the Format 2 post-processing (module docs): per stage,
/// the patterns `(primitive string, action)`.
fn stages() -> Vec<Vec<(Vec<Primitive>, Action)>> {
    let with = |take_approach: bool, take_retreat: bool| -> Vec<(Vec<Primitive>, Action)> {
        Action::ALL
            .iter()
            .map(|&a| {
                let p = a.primitives();
                let lo = if take_approach { 0 } else { 1 };
                let hi = if take_retreat { p.len() } else { p.len() - 1 };
                (p[lo..hi].to_vec(), a)
            })
            .collect()
    };
    vec![
        with(true, true),
        with(true, false),
        with(false, true),
        with(false, false),
    ]
}

/// One token of the post-processing: an action already recognised, or a primitive not
/// yet explained.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Token {
    Action(Action),
    Primitive(Primitive),
}

/// Format 2 → actions: the ordered substitutions of §III-C.1 on the run-collapsed
/// primitive labels of one sequence (module docs). Primitives no pattern explains are
/// dropped.
pub fn primitives_to_actions(labels: &[Primitive]) -> Vec<Action> {
    let mut tokens: Vec<Token> = collapse_runs(labels)
        .into_iter()
        .map(Token::Primitive)
        .collect();
    for stage in stages() {
        let mut out = Vec::with_capacity(tokens.len());
        let mut k = 0;
        while k < tokens.len() {
            // The longest pattern of this stage that matches at k (primitives only).
            let mut best: Option<(usize, Action)> = None;
            for (pat, a) in &stage {
                if pat.is_empty() || k + pat.len() > tokens.len() {
                    continue;
                }
                let hit = pat
                    .iter()
                    .zip(&tokens[k..k + pat.len()])
                    .all(|(p, t)| *t == Token::Primitive(*p));
                if hit && best.is_none_or(|(len, _)| pat.len() > len) {
                    best = Some((pat.len(), *a));
                }
            }
            match best {
                Some((len, a)) => {
                    out.push(Token::Action(a));
                    k += len;
                }
                None => {
                    out.push(tokens[k]);
                    k += 1;
                }
            }
        }
        tokens = out;
    }
    tokens
        .into_iter()
        .filter_map(|t| match t {
            Token::Action(a) => Some(a),
            Token::Primitive(_) => None,
        })
        .collect()
}

/// Format 1 → actions: collapse runs of action labels (one action per run).
pub fn actions_from_format1(labels: &[Action]) -> Vec<Action> {
    collapse_runs(labels)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use Primitive as P;

    fn expand(ps: &[Primitive], n: usize) -> Vec<Primitive> {
        ps.iter().flat_map(|&p| std::iter::repeat_n(p, n)).collect()
    }

    #[test]
    fn complete_actions_are_recognised_from_frames() {
        for a in Action::ALL {
            assert_eq!(primitives_to_actions(&expand(a.primitives(), 4)), vec![a]);
        }
    }

    /// Table I's example, a grasp followed by a rotation of the same object: the
    /// continuous sequences of §IV-B do not approach the object again, so the second
    /// action lacks its approach (A G W | G R E → g_, r_).
    #[test]
    fn table1_like_pair_and_ordering() {
        let seq = [
            P::Approach,
            P::Grasp,
            P::RemoveWithObject,
            P::Grasp,
            P::Rotate,
            P::Remove,
        ];
        assert_eq!(
            primitives_to_actions(&expand(&seq, 3)),
            vec![Action::PickUp, Action::Rotate]
        );
        // The paper's order argument: a complete rotation followed by a complete push
        // forward; substituting the shorter grasp+rotate first would strand the
        // approach and retreat primitives.
        let seq = [
            P::Approach,
            P::Grasp,
            P::Rotate,
            P::Remove,
            P::Approach,
            P::PushForward,
            P::Remove,
        ];
        assert_eq!(
            primitives_to_actions(&seq),
            vec![Action::Rotate, Action::PushForward]
        );
        // Neither approach nor retreat: grasp + rotate is a rotation (the paper's
        // `54 → r_`).
        assert_eq!(
            primitives_to_actions(&[P::Grasp, P::Rotate]),
            vec![Action::Rotate]
        );
        // Move-side vs. push-side: the grasp decides.
        assert_eq!(
            primitives_to_actions(&[P::Approach, P::Grasp, P::PushSide, P::Remove]),
            vec![Action::MoveSide]
        );
        assert_eq!(
            primitives_to_actions(&[P::Approach, P::PushSide, P::Remove]),
            vec![Action::PushSide]
        );
        // An unexplained lone primitive is dropped.
        assert_eq!(primitives_to_actions(&[P::Remove]), vec![]);
    }

    #[test]
    fn indices_round_trip_and_reject_unknown() {
        for p in Primitive::ALL {
            assert_eq!(Primitive::from_index(p.index()).unwrap(), p);
        }
        for a in Action::ALL {
            assert_eq!(Action::from_index(a.index()).unwrap(), a);
            assert_eq!(a.core().len() + 2, a.primitives().len());
        }
        assert!(Primitive::from_index(7).is_err());
        assert!(Action::from_index(5).is_err());
        assert_eq!(collapse_runs(&[1, 1, 2, 2, 2, 1]), vec![1, 2, 1]);
    }
}
