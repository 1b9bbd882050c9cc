//! HMMs over motor primitives (paper 07 §III-B): one composite left-to-right model
//! whose paths are the actions, observing the SVM's per-frame primitive decisions.
//!
//! **Topology** ([`Topology`]). Every action is a path of *segments*; a state is one
//! segment of one action's path, and states of the same segment class share one
//! emission distribution.
//! - [`Approach::Composite`] (Approach 2, Fig. 4 right): segments are the primitives of
//!   the action ([`crate::labels::Action::primitives`]); the emission of a primitive
//!   state is the row of the SVM's confusion matrix for that primitive, shared by every
//!   action that contains it.
//! - [`Approach::ActionsAsPrimitives`] (Approach 1, Fig. 4 left): approach, one
//!   manipulation segment per action (everything between approach and retreat), and
//!   retreat (remove, with or without the object).
//!
//! **Training** is supervised, as in the paper: frames are labelled with their action
//! and primitive, so the state of every frame is known and the initial, transition and
//! emission probabilities are maximum-likelihood counts ("the transition probabilities
//! are calculated directly from the training data"; "the observation matrix B
//! corresponds to the confusion matrix of the classifier"). Optional pseudo-counts
//! smooth unseen transitions (within a path, forward only) and unseen emissions.
//!
//! **Recognition** runs Viterbi (log space) over the states; the action is the path the
//! best state sequence runs through, and the primitives are its states' segments. A
//! sequence no path explains (probability zero) is *unrecognised* (the tables' `unrec`
//! column).

use crate::error::{Error, Result};
use crate::labels::{Action, Primitive};
use serde::{Deserialize, Serialize};

/// How actions are built from segments (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Approach {
    /// Approach 1: approach, the action's manipulation as one segment, retreat.
    ActionsAsPrimitives,
    /// Approach 2: the action's primitives.
    Composite,
}

/// The states of a composite model: per action a path of segment classes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Topology {
    /// The construction.
    pub approach: Approach,
    /// Number of segment classes (emission distributions).
    pub n_classes: usize,
    /// Per action (index order of [`Action::ALL`]): its segment classes in order.
    pub paths: Vec<Vec<usize>>,
}

impl Topology {
    /// The topology of `approach` for the paper's five actions.
    pub fn new(approach: Approach) -> Topology {
        let paths = Action::ALL
            .iter()
            .map(|&a| match approach {
                Approach::Composite => a.primitives().iter().map(|p| p.index()).collect(),
                // 0 approach, 1 retreat, 2 + action: manipulation.
                Approach::ActionsAsPrimitives => vec![0, 2 + a.index(), 1],
            })
            .collect();
        let n_classes = match approach {
            Approach::Composite => Primitive::ALL.len(),
            Approach::ActionsAsPrimitives => 2 + Action::ALL.len(),
        };
        Topology {
            approach,
            n_classes,
            paths,
        }
    }

    /// The segment class of a frame of `action` labelled `primitive`.
    pub fn class_of(&self, action: Action, primitive: Primitive) -> usize {
        match self.approach {
            Approach::Composite => primitive.index(),
            Approach::ActionsAsPrimitives => match primitive {
                Primitive::Approach => 0,
                Primitive::Remove | Primitive::RemoveWithObject => 1,
                _ => 2 + action.index(),
            },
        }
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.paths.iter().map(Vec::len).sum()
    }
}

/// One labelled training sequence (an isolated action, with or without its approach
/// and retreat): per frame the true primitive and the observed symbol (the SVM's
/// decision, `0..n_symbols`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LabelledSequence {
    /// The action.
    pub action: Action,
    /// True primitive per frame.
    pub primitives: Vec<Primitive>,
    /// Observed symbol per frame.
    pub observed: Vec<usize>,
}

/// Training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HmmParams {
    /// Pseudo-count added to every forward transition within a path (stay, next, skip
    /// ahead) and to every path start; 0 is the paper's plain maximum likelihood.
    pub transition_pseudocount: f64,
    /// Pseudo-count added to every (class, symbol) emission count.
    pub emission_pseudocount: f64,
}

impl Default for HmmParams {
    fn default() -> Self {
        HmmParams {
            transition_pseudocount: 0.0,
            emission_pseudocount: 0.0,
        }
    }
}

/// The decoded path of one sequence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Decoded {
    /// The action whose path the best state sequence runs through.
    pub action: Action,
    /// The segment class of each frame.
    pub segments: Vec<usize>,
    /// `ln P(X, q* | λ)` of the best path.
    pub log_probability: f64,
}

/// A trained composite primitive HMM (module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PrimitiveHmm {
    topology: Topology,
    n_symbols: usize,
    /// Per state: (action index, position in its path, segment class).
    states: Vec<(usize, usize, usize)>,
    #[serde(with = "as_probabilities")]
    log_start: Vec<f64>,
    /// Row-major `S × S`.
    #[serde(with = "as_probabilities")]
    log_trans: Vec<f64>,
    /// Row-major `C × n_symbols`.
    #[serde(with = "as_probabilities")]
    log_emit: Vec<f64>,
}

/// Log-probabilities are stored as probabilities (JSON has no `-∞`).
mod as_probabilities {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(logs: &[f64], s: S) -> Result<S::Ok, S::Error> {
        logs.iter()
            .map(|l| l.exp())
            .collect::<Vec<f64>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let p = Vec::<f64>::deserialize(d)?;
        if let Some(x) = p.iter().find(|x| !(0.0..=1.0).contains(*x)) {
            return Err(serde::de::Error::custom(format!(
                "probability {x} outside [0, 1]"
            )));
        }
        Ok(p.iter()
            .map(|&x| if x > 0.0 { x.ln() } else { f64::NEG_INFINITY })
            .collect())
    }
}

/// Reusable Viterbi buffers.
#[derive(Debug, Clone, Default)]
pub struct HmmWorkspace {
    delta: Vec<f64>,
    next: Vec<f64>,
    back: Vec<usize>,
}

impl HmmWorkspace {
    /// An empty workspace.
    pub fn new() -> Self {
        Self::default()
    }
}

fn ln(x: f64) -> f64 {
    if x > 0.0 {
        x.ln()
    } else {
        f64::NEG_INFINITY
    }
}

impl PrimitiveHmm {
    /// Trains by counting (module docs). `n_symbols`: the observation alphabet (7 for
    /// the SVM's primitives).
    ///
    /// Errors: no sequences, an empty sequence, mismatched lengths, symbols beyond
    /// `n_symbols`, a frame whose primitive is not on its action's path, negative or
    /// non-finite pseudo-counts, a segment class never observed without a pseudo-count.
    pub fn train(
        topology: &Topology,
        sequences: &[LabelledSequence],
        n_symbols: usize,
        params: &HmmParams,
    ) -> Result<PrimitiveHmm> {
        for (name, v) in [
            ("transition_pseudocount", params.transition_pseudocount),
            ("emission_pseudocount", params.emission_pseudocount),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "pseudo-counts must be finite and non-negative",
                });
            }
        }
        if sequences.is_empty() {
            return Err(Error::Empty {
                what: "HMM training sequences",
            });
        }
        if n_symbols == 0 {
            return Err(Error::Empty {
                what: "observation alphabet",
            });
        }
        let mut states = Vec::new();
        for (a, path) in topology.paths.iter().enumerate() {
            for (k, &c) in path.iter().enumerate() {
                if c >= topology.n_classes {
                    return Err(Error::UnknownLabel {
                        label: c.to_string(),
                        context: "segment class of the topology",
                    });
                }
                states.push((a, k, c));
            }
        }
        let s = states.len();
        let state_of = |a: usize, k: usize| -> usize {
            topology.paths[..a].iter().map(Vec::len).sum::<usize>() + k
        };
        let mut start = vec![0.0; s];
        let mut trans = vec![0.0; s * s];
        let mut emit = vec![0.0; topology.n_classes * n_symbols];
        for seq in sequences {
            if seq.primitives.is_empty() {
                return Err(Error::Empty {
                    what: "training sequence",
                });
            }
            if seq.primitives.len() != seq.observed.len() {
                return Err(Error::DimensionMismatch {
                    what: "primitives vs. observations",
                    expected: seq.primitives.len(),
                    got: seq.observed.len(),
                });
            }
            let a = seq.action.index();
            let path = &topology.paths[a];
            let mut prev: Option<usize> = None;
            let mut pos = 0usize;
            for (&p, &o) in seq.primitives.iter().zip(&seq.observed) {
                if o >= n_symbols {
                    return Err(Error::UnknownLabel {
                        label: o.to_string(),
                        context: "observed symbol beyond the alphabet",
                    });
                }
                let c = topology.class_of(seq.action, p);
                // The first position at or after the current one with this class.
                let k = (pos..path.len()).find(|&k| path[k] == c).ok_or_else(|| {
                    Error::UnknownLabel {
                        label: format!("{} in {}", p.name(), seq.action.label()),
                        context: "primitive not on the action's path (or out of order)",
                    }
                })?;
                pos = k;
                let st = state_of(a, k);
                match prev {
                    None => start[st] += 1.0,
                    Some(q) => trans[q * s + st] += 1.0,
                }
                emit[c * n_symbols + o] += 1.0;
                prev = Some(st);
            }
        }
        // Pseudo-counts: forward moves within a path.
        if params.transition_pseudocount > 0.0 {
            let pc = params.transition_pseudocount;
            for (a, path) in topology.paths.iter().enumerate() {
                for k in 0..path.len() {
                    let q = state_of(a, k);
                    start[q] += pc;
                    for k2 in k..path.len() {
                        trans[q * s + state_of(a, k2)] += pc;
                    }
                }
            }
        }
        let total_start: f64 = start.iter().sum();
        let log_start = start.iter().map(|c| ln(c / total_start)).collect();
        let mut log_trans = vec![f64::NEG_INFINITY; s * s];
        for q in 0..s {
            let row = &trans[q * s..(q + 1) * s];
            let sum: f64 = row.iter().sum();
            if sum > 0.0 {
                for (l, c) in log_trans[q * s..(q + 1) * s].iter_mut().zip(row) {
                    *l = ln(c / sum);
                }
            }
        }
        let mut log_emit = vec![f64::NEG_INFINITY; topology.n_classes * n_symbols];
        for c in 0..topology.n_classes {
            let row = &mut emit[c * n_symbols..(c + 1) * n_symbols];
            for v in row.iter_mut() {
                *v += params.emission_pseudocount;
            }
            let sum: f64 = row.iter().sum();
            if !(sum > 0.0) {
                return Err(Error::NoExamples {
                    class: format!("segment class {c}"),
                });
            }
            for (l, v) in log_emit[c * n_symbols..(c + 1) * n_symbols]
                .iter_mut()
                .zip(row.iter())
            {
                *l = ln(v / sum);
            }
        }
        Ok(PrimitiveHmm {
            topology: topology.clone(),
            n_symbols,
            states,
            log_start,
            log_trans,
            log_emit,
        })
    }

    /// The topology.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// `ln P(symbol | segment class)`, row-major `classes × symbols`.
    pub fn log_emissions(&self) -> &[f64] {
        &self.log_emit
    }

    /// Viterbi decoding of observed symbols; `Ok(None)` if no path explains them
    /// (unrecognised). Ties go to the lower state index. Errors: an empty sequence or
    /// a symbol beyond the alphabet.
    pub fn decode(&self, observed: &[usize], ws: &mut HmmWorkspace) -> Result<Option<Decoded>> {
        if observed.is_empty() {
            return Err(Error::Empty {
                what: "sequence to decode",
            });
        }
        if let Some(&o) = observed.iter().find(|&&o| o >= self.n_symbols) {
            return Err(Error::UnknownLabel {
                label: o.to_string(),
                context: "observed symbol beyond the alphabet",
            });
        }
        let s = self.states.len();
        let t_len = observed.len();
        let ns = self.n_symbols;
        let emit = |q: usize, o: usize| self.log_emit[self.states[q].2 * ns + o];
        ws.delta.clear();
        ws.delta
            .extend((0..s).map(|q| self.log_start[q] + emit(q, observed[0])));
        ws.back.clear();
        ws.back.resize(t_len * s, 0);
        ws.next.clear();
        ws.next.resize(s, f64::NEG_INFINITY);
        for (t, &o) in observed.iter().enumerate().skip(1) {
            for j in 0..s {
                let (mut best, mut arg) = (f64::NEG_INFINITY, 0);
                for i in 0..s {
                    let v = ws.delta[i] + self.log_trans[i * s + j];
                    if v > best {
                        best = v;
                        arg = i;
                    }
                }
                ws.next[j] = best + emit(j, o);
                ws.back[t * s + j] = arg;
            }
            std::mem::swap(&mut ws.delta, &mut ws.next);
        }
        let (mut best, mut q) = (f64::NEG_INFINITY, 0);
        for (i, &v) in ws.delta.iter().enumerate() {
            if v > best {
                best = v;
                q = i;
            }
        }
        if best == f64::NEG_INFINITY {
            return Ok(None);
        }
        let mut segments = vec![0; t_len];
        let action = self.states[q].0;
        for t in (0..t_len).rev() {
            segments[t] = self.states[q].2;
            if t > 0 {
                q = ws.back[t * s + q];
            }
        }
        Ok(Some(Decoded {
            action: Action::from_index(action)?,
            segments,
            log_probability: best,
        }))
    }

    /// Serialises the model as JSON.
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Loads a model from JSON.
    pub fn from_json(json: &str) -> Result<Self> {
        let m: PrimitiveHmm = serde_json::from_str(json)?;
        let s = m.states.len();
        if m.log_start.len() != s
            || m.log_trans.len() != s * s
            || m.log_emit.len() != m.topology.n_classes * m.n_symbols
            || s != m.topology.n_states()
        {
            return Err(Error::DimensionMismatch {
                what: "primitive HMM tables",
                expected: s,
                got: m.log_start.len(),
            });
        }
        if let Some(v) = m
            .log_start
            .iter()
            .chain(&m.log_trans)
            .chain(&m.log_emit)
            .find(|v| v.is_nan() || **v == f64::INFINITY)
        {
            return Err(Error::NonFinite {
                what: "primitive HMM log-probability",
                value: *v,
            });
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use Primitive as P;

    fn seq(action: Action, reps: usize, noise: Option<(usize, usize)>) -> LabelledSequence {
        let primitives: Vec<Primitive> = action
            .primitives()
            .iter()
            .flat_map(|&p| std::iter::repeat_n(p, reps))
            .collect();
        let mut observed: Vec<usize> = primitives.iter().map(|p| p.index()).collect();
        if let Some((t, o)) = noise {
            observed[t] = o;
        }
        LabelledSequence {
            action,
            primitives,
            observed,
        }
    }

    fn training() -> Vec<LabelledSequence> {
        let mut v = Vec::new();
        for a in Action::ALL {
            for r in 3..6 {
                v.push(seq(a, r, None));
                // Confusions the SVM makes: push-side frames read as grasp.
                v.push(seq(a, r, Some((r, P::Grasp.index()))));
            }
        }
        v
    }

    /// Viterbi equals brute force over all state paths of a short sequence.
    #[test]
    fn viterbi_equals_brute_force() {
        let hmm = PrimitiveHmm::train(
            &Topology::new(Approach::Composite),
            &training(),
            7,
            &HmmParams {
                transition_pseudocount: 0.1,
                emission_pseudocount: 0.1,
            },
        )
        .unwrap();
        let obs = [0usize, 1, 4, 4];
        let s = hmm.states.len();
        let mut best = f64::NEG_INFINITY;
        let mut path = vec![0usize; obs.len()];
        let mut best_path = path.clone();
        loop {
            let mut v = hmm.log_start[path[0]] + hmm.log_emit[hmm.states[path[0]].2 * 7 + obs[0]];
            for t in 1..obs.len() {
                v += hmm.log_trans[path[t - 1] * s + path[t]]
                    + hmm.log_emit[hmm.states[path[t]].2 * 7 + obs[t]];
            }
            if v > best {
                best = v;
                best_path = path.clone();
            }
            // Next path (odometer).
            let mut k = obs.len();
            loop {
                if k == 0 {
                    break;
                }
                k -= 1;
                path[k] += 1;
                if path[k] < s {
                    break;
                }
                path[k] = 0;
            }
            if path.iter().all(|&q| q == 0) {
                break;
            }
        }
        let d = hmm.decode(&obs, &mut HmmWorkspace::new()).unwrap().unwrap();
        assert!((d.log_probability - best).abs() < 1e-9);
        assert_eq!(d.action.index(), hmm.states[best_path[0]].0);
    }

    #[test]
    fn isolated_actions_are_recognised_and_unexplained_ones_are_unrec() {
        let hmm = PrimitiveHmm::train(
            &Topology::new(Approach::Composite),
            &training(),
            7,
            &HmmParams::default(),
        )
        .unwrap();
        let mut ws = HmmWorkspace::new();
        for a in Action::ALL {
            let s = seq(a, 4, None);
            assert_eq!(hmm.decode(&s.observed, &mut ws).unwrap().unwrap().action, a);
        }
        // Plain maximum likelihood: rotate never follows push-forward.
        let odd = [P::Approach, P::PushForward, P::Rotate].map(|p| p.index());
        assert!(hmm.decode(&odd, &mut ws).unwrap().is_none());
        // Approach 1 works on the same data.
        let h1 = PrimitiveHmm::train(
            &Topology::new(Approach::ActionsAsPrimitives),
            &training(),
            7,
            &HmmParams::default(),
        )
        .unwrap();
        for a in Action::ALL {
            let s = seq(a, 5, None);
            assert_eq!(h1.decode(&s.observed, &mut ws).unwrap().unwrap().action, a);
        }
        let back = PrimitiveHmm::from_json(&hmm.to_json().unwrap()).unwrap();
        assert_eq!(back, hmm);
    }

    #[test]
    fn bad_input_is_an_error() {
        let t = Topology::new(Approach::Composite);
        let p = HmmParams::default();
        assert!(PrimitiveHmm::train(&t, &[], 7, &p).is_err());
        let mut s = seq(Action::PickUp, 3, None);
        s.observed.pop();
        assert!(PrimitiveHmm::train(&t, &[s], 7, &p).is_err());
        let mut s = seq(Action::PickUp, 3, None);
        s.observed[0] = 9;
        assert!(PrimitiveHmm::train(&t, &[s], 7, &p).is_err());
        // Rotate is not on the pick-up path.
        let mut s = seq(Action::PickUp, 3, None);
        s.primitives[4] = P::Rotate;
        assert!(PrimitiveHmm::train(&t, &[s], 7, &p).is_err());
        // Classes never seen and no pseudo-count.
        assert!(matches!(
            PrimitiveHmm::train(&t, &[seq(Action::PickUp, 3, None)], 7, &p),
            Err(Error::NoExamples { .. })
        ));
        let bad = HmmParams {
            emission_pseudocount: -1.0,
            ..p.clone()
        };
        assert!(PrimitiveHmm::train(&t, &training(), 7, &bad).is_err());
        let hmm = PrimitiveHmm::train(&t, &training(), 7, &p).unwrap();
        assert!(hmm.decode(&[], &mut HmmWorkspace::new()).is_err());
        assert!(hmm.decode(&[8], &mut HmmWorkspace::new()).is_err());
        assert!(PrimitiveHmm::from_json("{}").is_err());
    }
}
