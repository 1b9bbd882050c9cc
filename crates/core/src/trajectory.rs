//! Time series of fixed-dimension samples, named 3-D marker sets and label sequences.
//!
//! A [`Trajectory`] holds `len()` samples of `dim()` values each, stored row-major
//! (one row per sample, samples contiguous), with strictly increasing, finite time
//! stamps in seconds. Every constructor validates its input, so methods can trust it.

use crate::error::{check_finite, check_times, Error, Result};
use nalgebra::{DMatrix, Point3};
use serde::{Deserialize, Serialize};
use std::ops::Range;

/// Time stamps of two trajectories count as equal when they differ by at most this
/// many seconds (used by [`Trajectory::concat_channels`]); 1 ns.
pub const TIME_TOLERANCE_S: f64 = 1e-9;

/// Timestamped samples of a fixed dimension (rows = samples).
///
/// Invariants (checked by every constructor): at least one sample, `dim >= 1`,
/// finite values, finite and strictly increasing times.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TrajectoryData", into = "TrajectoryData")]
pub struct Trajectory {
    times: Vec<f64>,
    dim: usize,
    values: Vec<f64>,
}

/// The serialised form of a [`Trajectory`]; deserialising validates it.
#[derive(Serialize, Deserialize)]
struct TrajectoryData {
    times: Vec<f64>,
    dim: usize,
    values: Vec<f64>,
}

impl TryFrom<TrajectoryData> for Trajectory {
    type Error = Error;
    fn try_from(d: TrajectoryData) -> Result<Self> {
        Trajectory::new(d.times, d.dim, d.values)
    }
}

impl From<Trajectory> for TrajectoryData {
    fn from(t: Trajectory) -> Self {
        TrajectoryData {
            times: t.times,
            dim: t.dim,
            values: t.values,
        }
    }
}

impl Trajectory {
    /// A trajectory from time stamps (s) and row-major values (`times.len() * dim`).
    pub fn new(times: Vec<f64>, dim: usize, values: Vec<f64>) -> Result<Self> {
        if times.is_empty() {
            return Err(Error::Empty {
                what: "trajectory time stamps",
            });
        }
        if dim == 0 {
            return Err(Error::InvalidParameter {
                name: "dim",
                value: 0.0,
                reason: "a trajectory needs at least one channel",
            });
        }
        let expected = times
            .len()
            .checked_mul(dim)
            .ok_or(Error::InvalidParameter {
                name: "dim",
                value: dim as f64,
                reason: "samples x dim overflows usize",
            })?;
        if values.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "trajectory values (samples x dim)",
                expected,
                got: values.len(),
            });
        }
        check_times(&times)?;
        check_finite("trajectory values", &values)?;
        Ok(Trajectory { times, dim, values })
    }

    /// A trajectory from one slice per sample; all must have the same length.
    pub fn from_samples<S: AsRef<[f64]>>(times: Vec<f64>, samples: &[S]) -> Result<Self> {
        let dim = samples.first().map(|s| s.as_ref().len()).unwrap_or(0);
        if samples.len() != times.len() {
            return Err(Error::DimensionMismatch {
                what: "number of samples vs. time stamps",
                expected: times.len(),
                got: samples.len(),
            });
        }
        let mut values = Vec::with_capacity(dim * samples.len());
        for s in samples {
            let s = s.as_ref();
            if s.len() != dim {
                return Err(Error::DimensionMismatch {
                    what: "sample length",
                    expected: dim,
                    got: s.len(),
                });
            }
            values.extend_from_slice(s);
        }
        Trajectory::new(times, dim, values)
    }

    /// A trajectory from a matrix whose rows are samples.
    pub fn from_matrix(times: Vec<f64>, rows_are_samples: &DMatrix<f64>) -> Result<Self> {
        let (n, dim) = rows_are_samples.shape();
        if n != times.len() {
            return Err(Error::DimensionMismatch {
                what: "matrix rows vs. time stamps",
                expected: times.len(),
                got: n,
            });
        }
        let mut values = Vec::with_capacity(n * dim);
        for row in rows_are_samples.row_iter() {
            values.extend(row.iter());
        }
        Trajectory::new(times, dim, values)
    }

    /// A trajectory sampled every `dt_s` seconds from `start_s`.
    pub fn uniform(start_s: f64, dt_s: f64, dim: usize, values: Vec<f64>) -> Result<Self> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(Error::InvalidParameter {
                name: "dt_s",
                value: dt_s,
                reason: "the sampling interval must be finite and positive",
            });
        }
        if dim == 0 {
            return Err(Error::InvalidParameter {
                name: "dim",
                value: 0.0,
                reason: "a trajectory needs at least one channel",
            });
        }
        let n = values.len() / dim;
        let times = (0..n).map(|i| start_s + dt_s * i as f64).collect();
        Trajectory::new(times, dim, values)
    }

    /// Number of samples (always at least 1).
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Always `false`: a trajectory holds at least one sample. Present for API symmetry.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Number of channels per sample.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Time stamps in seconds.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// All values, row-major (sample after sample).
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Sample `i`, or `None` past the end.
    pub fn sample(&self, i: usize) -> Option<&[f64]> {
        if i >= self.len() {
            return None;
        }
        self.values.get(i * self.dim..(i + 1) * self.dim)
    }

    /// Iterator over samples in time order.
    pub fn samples(&self) -> std::slice::ChunksExact<'_, f64> {
        self.values.chunks_exact(self.dim)
    }

    /// Channel `c` as a vector over time, or `None` if `c >= dim()`.
    pub fn channel(&self, c: usize) -> Option<Vec<f64>> {
        (c < self.dim).then(|| self.samples().map(|s| s[c]).collect())
    }

    /// First time stamp (s).
    pub fn start_time(&self) -> f64 {
        self.times[0]
    }

    /// Last time stamp (s).
    pub fn end_time(&self) -> f64 {
        self.times[self.times.len() - 1]
    }

    /// `end_time() - start_time()` (s); 0 for a single sample.
    pub fn duration(&self) -> f64 {
        self.end_time() - self.start_time()
    }

    /// The samples as a matrix, one row per sample.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.len(), self.dim, &self.values)
    }

    /// The samples with indices in `range` (non-empty, within `0..len()`).
    pub fn slice(&self, range: Range<usize>) -> Result<Trajectory> {
        if range.start >= range.end {
            return Err(Error::Empty {
                what: "trajectory slice",
            });
        }
        if range.end > self.len() {
            return Err(Error::IndexOutOfRange {
                what: "trajectory slice end",
                index: range.end,
                len: self.len(),
            });
        }
        Ok(Trajectory {
            times: self.times[range.clone()].to_vec(),
            dim: self.dim,
            values: self.values[range.start * self.dim..range.end * self.dim].to_vec(),
        })
    }

    /// The samples whose time stamps lie in `[start_s, end_s]`.
    pub fn slice_time(&self, start_s: f64, end_s: f64) -> Result<Trajectory> {
        if !(start_s.is_finite() && end_s.is_finite() && start_s <= end_s) {
            return Err(Error::InvalidParameter {
                name: "end_s",
                value: end_s,
                reason: "time window must be finite with start_s <= end_s",
            });
        }
        let a = self.times.partition_point(|&t| t < start_s);
        let b = self.times.partition_point(|&t| t <= end_s);
        if a >= b {
            return Err(Error::Empty {
                what: "trajectory time window",
            });
        }
        self.slice(a..b)
    }

    /// Time normalised to `[0, 1]` (phase), keeping start time and duration so the
    /// original clock can be restored with [`TimeNormalized::denormalize`].
    ///
    /// Fails for a single sample (zero duration).
    pub fn normalize_time(&self) -> Result<TimeNormalized> {
        let duration_s = self.duration();
        if self.len() < 2 || duration_s <= 0.0 {
            return Err(Error::DegenerateGeometry {
                reason: format!(
                    "cannot normalise the time of a trajectory of {} sample(s) and duration {duration_s} s",
                    self.len()
                ),
            });
        }
        let start_s = self.start_time();
        let last = self.len() - 1;
        let times = self
            .times
            .iter()
            .enumerate()
            .map(|(i, &t)| {
                if i == last {
                    1.0
                } else {
                    (t - start_s) / duration_s
                }
            })
            .collect::<Vec<_>>();
        // Rounding cannot break strict monotonicity for distinct finite inputs unless
        // they are closer than one ulp of the duration; re-validate to be sure.
        check_times(&times)?;
        Ok(TimeNormalized {
            trajectory: Trajectory {
                times,
                dim: self.dim,
                values: self.values.clone(),
            },
            start_s,
            duration_s,
        })
    }

    /// Linear interpolation at time `t_s`, written into `out` (`dim()` values).
    ///
    /// Allocates nothing; `t_s` must lie within `[start_time(), end_time()]`.
    pub fn interpolate_into(&self, t_s: f64, out: &mut [f64]) -> Result<()> {
        if out.len() != self.dim {
            return Err(Error::DimensionMismatch {
                what: "interpolation output",
                expected: self.dim,
                got: out.len(),
            });
        }
        let (start, end) = (self.start_time(), self.end_time());
        if !(t_s >= start && t_s <= end) {
            return Err(Error::TimeOutOfRange { t: t_s, start, end });
        }
        // Index of the first time stamp > t_s, clamped so that [k-1, k] brackets t_s.
        let k = self.times.partition_point(|&t| t <= t_s);
        if k == 0 || k >= self.len() {
            // t_s equals the last (or the only) time stamp.
            let i = if k == 0 { 0 } else { self.len() - 1 };
            out.copy_from_slice(&self.values[i * self.dim..(i + 1) * self.dim]);
            return Ok(());
        }
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        let w = (t_s - t0) / (t1 - t0);
        let a = &self.values[(k - 1) * self.dim..k * self.dim];
        let b = &self.values[k * self.dim..(k + 1) * self.dim];
        lerp_into(a, b, w, out);
        Ok(())
    }

    /// Linear interpolation at time `t_s` (see [`Trajectory::interpolate_into`]).
    pub fn interpolate(&self, t_s: f64) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.dim];
        self.interpolate_into(t_s, &mut out)?;
        Ok(out)
    }

    /// Linear resampling to `n` samples evenly spaced from `start_time()` to
    /// `end_time()` (both kept exactly). `n >= 2`, and the trajectory must span a
    /// positive duration.
    pub fn resample_linear(&self, n: usize) -> Result<Trajectory> {
        if n < 2 {
            return Err(Error::InvalidParameter {
                name: "n",
                value: n as f64,
                reason: "resampling needs at least 2 samples",
            });
        }
        if self.len() < 2 {
            return Err(Error::DegenerateGeometry {
                reason: "cannot resample a single-sample trajectory".into(),
            });
        }
        let (start, end) = (self.start_time(), self.end_time());
        let step = (end - start) / (n - 1) as f64;
        let too_many = || Error::InvalidParameter {
            name: "n",
            value: n as f64,
            reason: "too many samples to allocate",
        };
        let total = n.checked_mul(self.dim).ok_or_else(too_many)?;
        let mut times = Vec::new();
        let mut values = Vec::new();
        if times.try_reserve_exact(n).is_err() || values.try_reserve_exact(total).is_err() {
            return Err(too_many());
        }
        values.resize(total, 0.0);
        let mut k = 1; // segment [k-1, k] of the source; advances monotonically
        for (i, out) in values.chunks_exact_mut(self.dim).enumerate() {
            let t = if i == n - 1 {
                end
            } else {
                start + step * i as f64
            };
            times.push(t);
            while k < self.len() - 1 && self.times[k] < t {
                k += 1;
            }
            let (t0, t1) = (self.times[k - 1], self.times[k]);
            let w = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
            let a = &self.values[(k - 1) * self.dim..k * self.dim];
            let b = &self.values[k * self.dim..(k + 1) * self.dim];
            lerp_into(a, b, w, out);
        }
        Trajectory::new(times, self.dim, values).map_err(|e| match e {
            // Only possible when the span is so short that evenly spaced times collide.
            Error::NonMonotonicTime { .. } => Error::DegenerateGeometry {
                reason: format!(
                    "{n} samples do not fit in a span of {} s without repeated time stamps",
                    end - start
                ),
            },
            other => other,
        })
    }

    /// Finite-difference time derivative (units of the values per second), at the same
    /// time stamps.
    ///
    /// Three-point Lagrange differences on the (possibly non-uniform) time grid:
    /// central in the interior, one-sided at both ends, so the result is exact for
    /// quadratic motion. Two samples give the constant slope. Needs `len() >= 2`.
    pub fn velocities(&self) -> Result<Trajectory> {
        let n = self.len();
        if n < 2 {
            return Err(Error::DegenerateGeometry {
                reason: "velocities need at least 2 samples".into(),
            });
        }
        let d = self.dim;
        let mut values = vec![0.0; n * d];
        if n == 2 {
            let dt = self.times[1] - self.times[0];
            for c in 0..d {
                let v = (self.values[d + c] - self.values[c]) / dt;
                values[c] = v;
                values[d + c] = v;
            }
        } else {
            for i in 0..n {
                // Node triple around i: (i-1, i, i+1), shifted inwards at the ends.
                let m = i.clamp(1, n - 2);
                let ts = [self.times[m - 1], self.times[m], self.times[m + 1]];
                let w = lagrange_derivative_weights(ts, self.times[i]);
                for c in 0..d {
                    values[i * d + c] = w[0] * self.values[(m - 1) * d + c]
                        + w[1] * self.values[m * d + c]
                        + w[2] * self.values[(m + 1) * d + c];
                }
            }
        }
        Trajectory::new(self.times.clone(), d, values)
    }

    /// Channels of `self` followed by those of `other`, which must have the same time
    /// stamps (within [`TIME_TOLERANCE_S`]).
    pub fn concat_channels(&self, other: &Trajectory) -> Result<Trajectory> {
        if other.len() != self.len() {
            return Err(Error::DimensionMismatch {
                what: "samples of the trajectories to concatenate",
                expected: self.len(),
                got: other.len(),
            });
        }
        if let Some(i) = self
            .times
            .iter()
            .zip(&other.times)
            .position(|(a, b)| (a - b).abs() > TIME_TOLERANCE_S)
        {
            return Err(Error::InvalidParameter {
                name: "other.times",
                value: other.times[i],
                reason: "time stamps differ from self's; resample first",
            });
        }
        let dim = self.dim + other.dim;
        let mut values = Vec::with_capacity(self.len() * dim);
        for (a, b) in self.samples().zip(other.samples()) {
            values.extend_from_slice(a);
            values.extend_from_slice(b);
        }
        Ok(Trajectory {
            times: self.times.clone(),
            dim,
            values,
        })
    }

    /// The same samples with time stamps shifted by `offset_s`.
    pub fn shift_time(&self, offset_s: f64) -> Result<Trajectory> {
        Trajectory::new(
            self.times.iter().map(|t| t + offset_s).collect(),
            self.dim,
            self.values.clone(),
        )
    }
}

/// `out = (1 - w) a + w b`: a convex combination for `w` in `[0, 1]` that returns
/// `a` and `b` exactly at the ends (unlike `a + w (b - a)`).
fn lerp_into(a: &[f64], b: &[f64], w: f64, out: &mut [f64]) {
    for ((o, &x0), &x1) in out.iter_mut().zip(a).zip(b) {
        *o = (1.0 - w) * x0 + w * x1;
    }
}

/// Weights `w` with `f'(x) ≈ Σ w_k f(t_k)` from the quadratic through three nodes.
fn lagrange_derivative_weights(t: [f64; 3], x: f64) -> [f64; 3] {
    // L_j'(x) = Σ_{m≠j} Π_{l≠j,m} (x - t_l) / Π_{l≠j} (t_j - t_l).
    let mut w = [0.0; 3];
    for j in 0..3 {
        let (a, b) = ((j + 1) % 3, (j + 2) % 3);
        let denom = (t[j] - t[a]) * (t[j] - t[b]);
        w[j] = ((x - t[b]) + (x - t[a])) / denom;
    }
    w
}

/// A trajectory on the phase axis `[0, 1]` with the clock it came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeNormalized {
    /// The samples, time stamps in `[0, 1]` (first 0, last 1).
    pub trajectory: Trajectory,
    /// Original start time (s).
    pub start_s: f64,
    /// Original duration (s), > 0.
    pub duration_s: f64,
}

impl TimeNormalized {
    /// Back to the original clock: `t = start_s + phase * duration_s`.
    pub fn denormalize(&self) -> Result<Trajectory> {
        self.with_clock(self.start_s, self.duration_s)
    }

    /// The same movement played from `start_s` over `duration_s` seconds
    /// (re-timing keeps the shape).
    pub fn with_clock(&self, start_s: f64, duration_s: f64) -> Result<Trajectory> {
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(Error::InvalidParameter {
                name: "duration_s",
                value: duration_s,
                reason: "the duration must be finite and positive",
            });
        }
        let tr = &self.trajectory;
        Trajectory::new(
            tr.times.iter().map(|p| start_s + p * duration_s).collect(),
            tr.dim,
            tr.values.clone(),
        )
    }
}

/// Named 3-D markers per frame; a marker not seen in a frame is `None` (never NaN).
///
/// Positions are in metres in the frame the recording names (usually world).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "MarkerSetData", into = "MarkerSetData")]
pub struct MarkerSet {
    names: Vec<String>,
    times: Vec<f64>,
    /// `times.len() * names.len()` entries, frame after frame.
    positions: Vec<Option<Point3<f64>>>,
}

#[derive(Serialize, Deserialize)]
struct MarkerSetData {
    names: Vec<String>,
    times: Vec<f64>,
    frames: Vec<Vec<Option<[f64; 3]>>>,
}

impl TryFrom<MarkerSetData> for MarkerSet {
    type Error = Error;
    fn try_from(d: MarkerSetData) -> Result<Self> {
        if d.frames.len() != d.times.len() {
            return Err(Error::DimensionMismatch {
                what: "marker frames vs. time stamps",
                expected: d.times.len(),
                got: d.frames.len(),
            });
        }
        let mut set = MarkerSet::new(d.names)?;
        for (t, frame) in d.times.into_iter().zip(d.frames) {
            let frame: Vec<_> = frame.into_iter().map(|p| p.map(Point3::from)).collect();
            set.push_frame(t, &frame)?;
        }
        Ok(set)
    }
}

impl From<MarkerSet> for MarkerSetData {
    fn from(m: MarkerSet) -> Self {
        let frames = (0..m.len())
            .map(|i| {
                m.frame(i)
                    .unwrap_or(&[])
                    .iter()
                    .map(|p| p.map(|p| [p.x, p.y, p.z]))
                    .collect()
            })
            .collect();
        MarkerSetData {
            names: m.names,
            times: m.times,
            frames,
        }
    }
}

impl MarkerSet {
    /// An empty set (no frames yet) of uniquely named markers.
    pub fn new(names: Vec<String>) -> Result<Self> {
        if names.is_empty() {
            return Err(Error::Empty {
                what: "marker names",
            });
        }
        let mut sorted: Vec<&String> = names.iter().collect();
        sorted.sort();
        if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
            return Err(Error::DuplicateName {
                what: "marker set",
                name: w[0].clone(),
            });
        }
        Ok(MarkerSet {
            names,
            times: Vec::new(),
            positions: Vec::new(),
        })
    }

    /// Appends a frame at `t_s` (after the last frame) with one entry per marker.
    /// On error nothing is appended.
    pub fn push_frame(&mut self, t_s: f64, frame: &[Option<Point3<f64>>]) -> Result<()> {
        if frame.len() != self.names.len() {
            return Err(Error::DimensionMismatch {
                what: "markers in frame",
                expected: self.names.len(),
                got: frame.len(),
            });
        }
        if !t_s.is_finite() {
            return Err(Error::NonFinite {
                what: "marker frame time",
                index: self.times.len(),
                value: t_s,
            });
        }
        if let Some(&prev) = self.times.last() {
            if t_s <= prev {
                return Err(Error::NonMonotonicTime {
                    index: self.times.len(),
                    previous: prev,
                    value: t_s,
                });
            }
        }
        for (m, p) in frame.iter().enumerate() {
            if let Some(p) = p {
                check_finite("marker position", p.coords.as_slice()).map_err(|e| match e {
                    Error::NonFinite { value, .. } => Error::NonFinite {
                        what: "marker position (index = marker)",
                        index: m,
                        value,
                    },
                    other => other,
                })?;
            }
        }
        self.times.push(t_s);
        self.positions.extend_from_slice(frame);
        Ok(())
    }

    /// Marker names in storage order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Frame time stamps (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// `true` when no frame has been pushed.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Index of the marker called `name`.
    pub fn marker_index(&self, name: &str) -> Result<usize> {
        self.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::UnknownName {
                what: "marker",
                name: name.to_owned(),
            })
    }

    /// Frame `i`: one entry per marker, or `None` past the end.
    pub fn frame(&self, i: usize) -> Option<&[Option<Point3<f64>>]> {
        if i >= self.len() {
            return None;
        }
        let m = self.names.len();
        self.positions.get(i * m..(i + 1) * m)
    }

    /// Position of marker `marker` in frame `frame` (`None` if missing or out of range).
    pub fn get(&self, frame: usize, marker: usize) -> Option<Point3<f64>> {
        if marker >= self.names.len() || frame >= self.len() {
            return None;
        }
        self.positions
            .get(frame * self.names.len() + marker)
            .copied()
            .flatten()
    }

    /// The track of one marker over all frames.
    pub fn track(&self, name: &str) -> Result<Vec<Option<Point3<f64>>>> {
        let m = self.marker_index(name)?;
        Ok((0..self.len()).map(|f| self.get(f, m)).collect())
    }

    /// The named markers as a trajectory of `3 * names.len()` channels
    /// (x, y, z per marker, in the order given). Fails on the first missing marker.
    pub fn to_trajectory(&self, names: &[&str]) -> Result<Trajectory> {
        if names.is_empty() {
            return Err(Error::Empty {
                what: "marker names to extract",
            });
        }
        let idx = names
            .iter()
            .map(|n| self.marker_index(n))
            .collect::<Result<Vec<_>>>()?;
        let mut values = Vec::with_capacity(self.len() * 3 * idx.len());
        for f in 0..self.len() {
            for (&m, &name) in idx.iter().zip(names) {
                let p = self.get(f, m).ok_or_else(|| Error::MissingMarker {
                    name: name.to_owned(),
                    frame: f,
                })?;
                values.extend_from_slice(&[p.x, p.y, p.z]);
            }
        }
        Trajectory::new(self.times.clone(), 3 * idx.len(), values)
    }
}

/// A label per time stamp (a primitive or action name per frame, say).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "LabelSequenceData", into = "LabelSequenceData")]
pub struct LabelSequence {
    times: Vec<f64>,
    labels: Vec<String>,
}

#[derive(Serialize, Deserialize)]
struct LabelSequenceData {
    times: Vec<f64>,
    labels: Vec<String>,
}

impl TryFrom<LabelSequenceData> for LabelSequence {
    type Error = Error;
    fn try_from(d: LabelSequenceData) -> Result<Self> {
        LabelSequence::new(d.times, d.labels)
    }
}

impl From<LabelSequence> for LabelSequenceData {
    fn from(l: LabelSequence) -> Self {
        LabelSequenceData {
            times: l.times,
            labels: l.labels,
        }
    }
}

impl LabelSequence {
    /// Labels with strictly increasing, finite time stamps (s); may be empty.
    pub fn new(times: Vec<f64>, labels: Vec<String>) -> Result<Self> {
        if times.len() != labels.len() {
            return Err(Error::DimensionMismatch {
                what: "labels vs. time stamps",
                expected: times.len(),
                got: labels.len(),
            });
        }
        check_times(&times)?;
        Ok(LabelSequence { times, labels })
    }

    /// Time stamps (s).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// Labels, one per time stamp.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// Number of labels.
    pub fn len(&self) -> usize {
        self.labels.len()
    }

    /// `true` when there are no labels.
    pub fn is_empty(&self) -> bool {
        self.labels.is_empty()
    }

    /// Runs of equal consecutive labels as `(label, first index, one past last index)`:
    /// the segmentation a per-frame labelling describes.
    pub fn segments(&self) -> Vec<(&str, usize, usize)> {
        let mut out: Vec<(&str, usize, usize)> = Vec::new();
        for (i, l) in self.labels.iter().enumerate() {
            match out.last_mut() {
                Some(last) if last.0 == l => last.2 = i + 1,
                _ => out.push((l, i, i + 1)),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn quad(times: &[f64]) -> Trajectory {
        // x(t) = 3 t^2 - 2 t + 1, y(t) = -t^2 + 0.5
        let samples: Vec<[f64; 2]> = times
            .iter()
            .map(|&t| [3.0 * t * t - 2.0 * t + 1.0, -t * t + 0.5])
            .collect();
        Trajectory::from_samples(times.to_vec(), &samples).unwrap()
    }

    #[test]
    fn validation_reports_the_offending_value() {
        assert!(matches!(
            Trajectory::new(vec![], 1, vec![]),
            Err(Error::Empty { .. })
        ));
        assert!(matches!(
            Trajectory::new(vec![0.0, 1.0], 2, vec![1.0; 3]),
            Err(Error::DimensionMismatch {
                expected: 4,
                got: 3,
                ..
            })
        ));
        match Trajectory::new(vec![0.0, 1.0, 1.0], 1, vec![0.0; 3]) {
            Err(Error::NonMonotonicTime { index, value, .. }) => {
                assert_eq!(index, 2);
                assert_eq!(value, 1.0);
            }
            other => panic!("unexpected {other:?}"),
        }
        match Trajectory::new(vec![0.0, 1.0], 2, vec![0.0, 1.0, f64::NAN, 2.0]) {
            Err(Error::NonFinite { index, .. }) => assert_eq!(index, 2),
            other => panic!("unexpected {other:?}"),
        }
        assert!(matches!(
            Trajectory::new(vec![0.0, f64::INFINITY], 1, vec![0.0; 2]),
            Err(Error::NonFinite { index: 1, .. })
        ));
        assert!(Trajectory::from_samples(vec![0.0, 1.0], &[vec![1.0, 2.0], vec![1.0]]).is_err());
        assert!(Trajectory::uniform(0.0, 0.0, 1, vec![1.0]).is_err());
    }

    #[test]
    fn accessors_and_matrix_round_trip() {
        let tr = Trajectory::uniform(1.0, 0.5, 2, vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]).unwrap();
        assert_eq!(tr.len(), 3);
        assert_eq!(tr.times(), &[1.0, 1.5, 2.0]);
        assert_eq!(tr.sample(1), Some(&[3.0, 4.0][..]));
        assert_eq!(tr.sample(3), None);
        assert_eq!(tr.channel(1), Some(vec![2.0, 4.0, 6.0]));
        assert_eq!(tr.channel(2), None);
        let m = tr.to_matrix();
        assert_eq!(m[(2, 0)], 5.0);
        assert_eq!(
            Trajectory::from_matrix(tr.times().to_vec(), &m).unwrap(),
            tr
        );
        assert_eq!(tr.duration(), 1.0);
    }

    #[test]
    fn huge_indices_and_sizes_are_none_or_errors_not_panics() {
        let tr = Trajectory::uniform(0.0, 1.0, 3, vec![0.0; 6]).unwrap();
        assert_eq!(tr.sample(usize::MAX), None);
        assert_eq!(tr.sample(2), None);
        assert!(matches!(
            tr.resample_linear(usize::MAX),
            Err(Error::InvalidParameter { name: "n", .. })
        ));
        let mut m = MarkerSet::new(vec!["a".into(), "b".into()]).unwrap();
        m.push_frame(0.0, &[None, None]).unwrap();
        assert_eq!(m.frame(usize::MAX), None);
        assert_eq!(m.get(usize::MAX, 0), None);
        assert_eq!(m.get(1, 0), None);
    }

    #[test]
    fn slicing() {
        let tr = Trajectory::uniform(0.0, 0.1, 1, (0..10).map(f64::from).collect()).unwrap();
        let s = tr.slice(2..5).unwrap();
        assert_eq!(s.values(), &[2.0, 3.0, 4.0]);
        assert!(tr.slice(5..5).is_err());
        assert!(tr.slice(8..11).is_err());
        let w = tr.slice_time(0.25, 0.5).unwrap();
        assert_eq!(w.values(), &[3.0, 4.0, 5.0]);
        assert!(tr.slice_time(0.21, 0.29).is_err());
    }

    #[test]
    fn time_normalisation_keeps_the_clock() {
        let tr = quad(&[2.0, 2.1, 2.5, 3.0, 4.0]);
        let n = tr.normalize_time().unwrap();
        assert_eq!(n.trajectory.times()[0], 0.0);
        assert_eq!(*n.trajectory.times().last().unwrap(), 1.0);
        assert_relative_eq!(n.trajectory.times()[2], 0.25, epsilon = 1e-15);
        assert_eq!(n.duration_s, 2.0);
        let back = n.denormalize().unwrap();
        for (a, b) in back.times().iter().zip(tr.times()) {
            assert_relative_eq!(a, b, epsilon = 1e-14);
        }
        assert_eq!(back.values(), tr.values());
        let slow = n.with_clock(0.0, 4.0).unwrap();
        assert_eq!(slow.duration(), 4.0);
        let single = Trajectory::new(vec![1.0], 1, vec![0.0]).unwrap();
        assert!(single.normalize_time().is_err());
    }

    #[test]
    fn interpolation_hand_computed() {
        let tr = Trajectory::new(vec![0.0, 1.0, 3.0], 1, vec![0.0, 10.0, 30.0]).unwrap();
        assert_eq!(tr.interpolate(0.5).unwrap(), vec![5.0]);
        assert_eq!(tr.interpolate(2.0).unwrap(), vec![20.0]);
        assert_eq!(tr.interpolate(3.0).unwrap(), vec![30.0]);
        assert_eq!(tr.interpolate(0.0).unwrap(), vec![0.0]);
        assert!(matches!(
            tr.interpolate(3.0001),
            Err(Error::TimeOutOfRange { .. })
        ));
        assert!(tr.interpolate(f64::NAN).is_err());
    }

    #[test]
    fn resampling_linear_data_is_exact() {
        let tr = Trajectory::new(vec![0.0, 0.3, 1.0, 2.0], 1, vec![0.0, 0.6, 2.0, 4.0]).unwrap();
        let r = tr.resample_linear(5).unwrap();
        assert_eq!(r.times(), &[0.0, 0.5, 1.0, 1.5, 2.0]);
        for (t, v) in r.times().iter().zip(r.values()) {
            assert_relative_eq!(*v, 2.0 * t, epsilon = 1e-12);
        }
        assert!(tr.resample_linear(1).is_err());
    }

    #[test]
    fn velocities_exact_for_quadratics_on_nonuniform_grids() {
        let tr = quad(&[0.0, 0.1, 0.35, 0.4, 0.9, 1.0]);
        let v = tr.velocities().unwrap();
        for (t, s) in v.times().iter().zip(v.samples()) {
            assert_relative_eq!(s[0], 6.0 * t - 2.0, epsilon = 1e-10);
            assert_relative_eq!(s[1], -2.0 * t, epsilon = 1e-10);
        }
        let two = Trajectory::new(vec![0.0, 2.0], 1, vec![1.0, 5.0]).unwrap();
        assert_eq!(two.velocities().unwrap().values(), &[2.0, 2.0]);
        assert!(Trajectory::new(vec![0.0], 1, vec![1.0])
            .unwrap()
            .velocities()
            .is_err());
    }

    #[test]
    fn channel_concatenation() {
        let a = Trajectory::uniform(0.0, 1.0, 1, vec![1.0, 2.0]).unwrap();
        let b = Trajectory::uniform(0.0, 1.0, 2, vec![3.0, 4.0, 5.0, 6.0]).unwrap();
        let c = a.concat_channels(&b).unwrap();
        assert_eq!(c.dim(), 3);
        assert_eq!(c.values(), &[1.0, 3.0, 4.0, 2.0, 5.0, 6.0]);
        let shifted = b.shift_time(0.5).unwrap();
        assert!(a.concat_channels(&shifted).is_err());
        let short = Trajectory::uniform(0.0, 1.0, 1, vec![1.0]).unwrap();
        assert!(a.concat_channels(&short).is_err());
    }

    #[test]
    fn serde_validates() {
        let tr = quad(&[0.0, 1.0]);
        let json = serde_json::to_string(&tr).unwrap();
        assert_eq!(serde_json::from_str::<Trajectory>(&json).unwrap(), tr);
        let bad = r#"{"times":[1.0,0.0],"dim":1,"values":[0.0,0.0]}"#;
        assert!(serde_json::from_str::<Trajectory>(bad).is_err());
    }

    #[test]
    fn marker_sets_keep_missing_markers_as_none() {
        let mut m = MarkerSet::new(vec!["hand".into(), "elbow".into()]).unwrap();
        m.push_frame(0.0, &[Some(Point3::new(1.0, 2.0, 3.0)), None])
            .unwrap();
        m.push_frame(
            0.1,
            &[
                Some(Point3::new(1.5, 2.0, 3.0)),
                Some(Point3::new(0.0, 0.0, 1.0)),
            ],
        )
        .unwrap();
        // Rejected frames leave the set untouched.
        assert!(m.push_frame(0.05, &[None, None]).is_err());
        assert!(m
            .push_frame(0.2, &[Some(Point3::new(f64::NAN, 0.0, 0.0)), None])
            .is_err());
        assert!(m.push_frame(0.2, &[None]).is_err());
        assert_eq!(m.len(), 2);
        assert_eq!(m.get(0, 1), None);
        assert_eq!(
            m.track("elbow").unwrap()[1],
            Some(Point3::new(0.0, 0.0, 1.0))
        );
        assert!(m.track("knee").is_err());
        let hand = m.to_trajectory(&["hand"]).unwrap();
        assert_eq!(hand.values(), &[1.0, 2.0, 3.0, 1.5, 2.0, 3.0]);
        assert!(matches!(
            m.to_trajectory(&["hand", "elbow"]),
            Err(Error::MissingMarker { frame: 0, .. })
        ));
        assert!(MarkerSet::new(vec!["a".into(), "a".into()]).is_err());
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("null"));
        assert_eq!(serde_json::from_str::<MarkerSet>(&json).unwrap(), m);
    }

    #[test]
    fn label_segments() {
        let l = LabelSequence::new(
            vec![0.0, 1.0, 2.0, 3.0],
            vec!["a".into(), "a".into(), "b".into(), "a".into()],
        )
        .unwrap();
        assert_eq!(l.segments(), vec![("a", 0, 2), ("b", 2, 3), ("a", 3, 4)]);
        assert!(LabelSequence::new(vec![0.0], vec![]).is_err());
    }
}
