//! Synthesis (paper 02 §4.1, paper 03 §4.4): the sequence of state means of a (usually
//! interpolated) model, expanded over time with the durations coded in the model, by a
//! linear spline.

use crate::error::{Error, Result};
use crate::hmm::Hmm;
use oac_core::Trajectory;

/// The movement of `model`: state `i`'s mean is placed at the middle of its expected
/// stay (the stays laid end to end, [`Hmm::expected_durations`]), joined linearly, held
/// constant before the first and after the last midpoint, and sampled at `n_samples`
/// equally spaced times over the total expected duration, in steps of `dt_s` seconds.
pub fn synthesize(model: &Hmm, n_samples: usize, dt_s: f64) -> Result<Trajectory> {
    if n_samples < 2 {
        return Err(Error::InvalidParameter {
            name: "n_samples",
            value: n_samples as f64,
            reason: "synthesis needs at least 2 samples",
        });
    }
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(Error::InvalidParameter {
            name: "dt_s",
            value: dt_s,
            reason: "the time step must be finite and positive",
        });
    }
    let d = model.dim();
    let durations = model.expected_durations();
    if let Some(x) = durations.iter().find(|x| !(x.is_finite() && **x > 0.0)) {
        return Err(Error::InvalidParameter {
            name: "expected duration",
            value: *x,
            reason: "every state needs a finite, positive expected stay",
        });
    }
    let total: f64 = durations.iter().sum();
    let mut knots = Vec::with_capacity(durations.len());
    let mut acc = 0.0;
    for dur in &durations {
        knots.push(acc + 0.5 * dur);
        acc += dur;
    }
    let means: Vec<&[f64]> = model
        .emissions()
        .iter()
        .map(|g| g.mean().as_slice())
        .collect();
    let mut values = Vec::with_capacity(n_samples * d);
    let mut k = 0;
    for s in 0..n_samples {
        let t = total * s as f64 / (n_samples - 1) as f64;
        while k + 1 < knots.len() && knots[k + 1] < t {
            k += 1;
        }
        if t <= knots[0] || knots.len() == 1 {
            values.extend_from_slice(means[0]);
        } else if k + 1 >= knots.len() {
            values.extend_from_slice(means[knots.len() - 1]);
        } else {
            let w = ((t - knots[k]) / (knots[k + 1] - knots[k])).clamp(0.0, 1.0);
            values.extend(
                means[k]
                    .iter()
                    .zip(means[k + 1])
                    .map(|(a, b)| (1.0 - w) * a + w * b),
            );
        }
    }
    let step = total * dt_s / (n_samples - 1) as f64;
    Ok(Trajectory::uniform(0.0, step, d, values)?)
}
