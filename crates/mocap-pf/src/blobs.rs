//! Skin-colour blobs: the hands and the head as three natural markers (paper §III-C, §IV).
//!
//! The pipeline of §IV after skin segmentation, per stereo pair:
//!
//! 1. [`BlobExtractor`]: connected components (8-connectivity) of each binary skin mask,
//!    with area, bounding box, centroid and second moments, specks below
//!    [`BlobParams::min_area`] dropped.
//! 2. [`BlobTracker`], one per camera: a constant-velocity model of each blob's centroid
//!    in the image that carries blobs through occlusions (state
//!    [`TrackState::Predicted`]) and through merges of two blobs into one
//!    ([`TrackState::Merged`]): "the state of the affected blobs from the last image is
//!    propagated to the current image, predicting their current position by using the
//!    linear motion model".
//! 3. [`match_stereo`]: left/right matching "taking into account their size, the ratio
//!    between the height and width of the bounding box, and the epipolar geometry", which
//!    discards background regions seen in one view only or off the epipolar line.
//! 4. [`triangulate`]: midpoint triangulation of matched centroids (oac-core). On a
//!    rectified rig a measured pair's depth comes instead from the disparity at which
//!    its two silhouettes agree best ([`silhouette_disparity`]; an extension of the
//!    paper, which triangulates the centroids): a centroid moves with every pixel one
//!    view sees and the other does not, so at 320 × 240 the hand's depth was off by up
//!    to a pixel of disparity (15–20 cm at 2.2 m) for whole holds of a pose.
//! 5. Identity ([`assign_head_and_hands`], kept over frames by track ids in
//!    [`StereoBlobTracker`]), giving the 3-D vectors `c_1, c_2, c_3` (left hand, right
//!    hand, head) of the distance cue `p_d` (§III-D); `None` where the paper sets
//!    `c_i = 0`.
//!
//! Image coordinates follow the house convention: x right, y down, pixel `(0, 0)` is the
//! centre of the top-left pixel. Image velocities are in pixels per frame. Centroids are
//! observed (distorted) pixels; stereo matching and triangulation undistort the centroid
//! (not every pixel), which is exact for distortion-free cameras.
//!
//! Allocation: [`BlobExtractor::extract`] allocates nothing after the first frame of a
//! given size (unless a frame has more components than any before it);
//! [`BlobTracker::update`] reuses its buffers except in the greedy fallback above
//! [`BRUTE_FORCE_MAX`]; [`match_stereo`] and [`StereoBlobTracker`] allocate a few
//! vectors of blob count length per frame.

use nalgebra::{Matrix2, Point2, Point3, Vector2};
use oac_core::StereoRig;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Largest number of rows and of columns for which [`match_stereo`] and the tracker's
/// association search all one-to-one assignments; beyond it they are greedy by cost.
pub const BRUTE_FORCE_MAX: usize = 6;

// ---------------------------------------------------------------------------------------
// Connected components
// ---------------------------------------------------------------------------------------

/// Settings of [`BlobExtractor::extract`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct BlobParams {
    /// Components with fewer pixels than this are noise specks and are dropped
    /// (0 and 1 keep everything). Default 10 (for 320 × 240 images).
    pub min_area: usize,
}

impl Default for BlobParams {
    fn default() -> Self {
        BlobParams { min_area: 10 }
    }
}

/// One connected component of a skin mask.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Number of pixels.
    pub area: usize,
    /// Bounding box `(x0, y0, x1, y1)`, inclusive pixel indices.
    pub bbox: (usize, usize, usize, usize),
    /// Mean of the pixel centres (px; `(0, 0)` is the top-left pixel's centre).
    pub centroid: Point2<f64>,
    /// Covariance of the pixel centres about the centroid (px²): `[[μ20, μ11], [μ11,
    /// μ02]] / area`, the blob's second central moments per pixel. A single pixel has
    /// zero covariance (pixels are treated as points).
    pub covariance: Matrix2<f64>,
}

impl Blob {
    /// Bounding-box width `x1 - x0 + 1` (px).
    pub fn width(&self) -> usize {
        self.bbox.2.saturating_sub(self.bbox.0) + 1
    }

    /// Bounding-box height `y1 - y0 + 1` (px).
    pub fn height(&self) -> usize {
        self.bbox.3.saturating_sub(self.bbox.1) + 1
    }

    /// Bounding-box aspect ratio height / width.
    pub fn aspect_ratio(&self) -> f64 {
        self.height() as f64 / self.width() as f64
    }

    /// `true` when the point lies in the bounding box grown by `margin_px` on each side
    /// (pixel centres at integers, so the box covers `[x0 - 0.5, x1 + 0.5]` before the
    /// margin).
    pub fn bbox_contains(&self, p: &Point2<f64>, margin_px: f64) -> bool {
        let (x0, y0, x1, y1) = self.bbox;
        let m = 0.5 + margin_px;
        p.x >= x0 as f64 - m && p.x <= x1 as f64 + m && p.y >= y0 as f64 - m && p.y <= y1 as f64 + m
    }
}

/// Running sums of one component during labelling.
#[derive(Debug, Clone, Copy)]
struct Accum {
    /// Rank of the component's first pixel in raster order (its root label's order).
    order: u32,
    area: u64,
    sx: u64,
    sy: u64,
    // Second-order sums in u128: below n · width² < 2^96.
    sxx: u128,
    sxy: u128,
    syy: u128,
    x0: usize,
    y0: usize,
    x1: usize,
    y1: usize,
}

impl Accum {
    fn new(order: u32) -> Self {
        Accum {
            order,
            area: 0,
            sx: 0,
            sy: 0,
            sxx: 0,
            sxy: 0,
            syy: 0,
            x0: usize::MAX,
            y0: usize::MAX,
            x1: 0,
            y1: 0,
        }
    }

    fn add(&mut self, x: usize, y: usize) {
        let (xu, yu) = (x as u64, y as u64);
        self.area += 1;
        self.sx += xu;
        self.sy += yu;
        // x, y < 2^32, so each product fits u64.
        self.sxx += u128::from(xu * xu);
        self.sxy += u128::from(xu * yu);
        self.syy += u128::from(yu * yu);
        self.x0 = self.x0.min(x);
        self.y0 = self.y0.min(y);
        self.x1 = self.x1.max(x);
        self.y1 = self.y1.max(y);
    }

    fn blob(&self) -> Blob {
        // Exact integer sums: first order < n · width < 2^64, second order in u128.
        let n = self.area as f64;
        let cx = self.sx as f64 / n;
        let cy = self.sy as f64 / n;
        let cxx = (self.sxx as f64 / n - cx * cx).max(0.0);
        let cyy = (self.syy as f64 / n - cy * cy).max(0.0);
        let cxy = self.sxy as f64 / n - cx * cy;
        Blob {
            area: self.area as usize,
            bbox: (self.x0, self.y0, self.x1, self.y1),
            centroid: Point2::new(cx, cy),
            covariance: Matrix2::new(cxx, cxy, cxy, cyy),
        }
    }
}

/// Root of a provisional label, with path halving.
fn find(parent: &mut [u32], mut a: u32) -> u32 {
    while parent[a as usize] != a {
        let grand = parent[parent[a as usize] as usize];
        parent[a as usize] = grand;
        a = grand;
    }
    a
}

/// Joins the sets of two labels; the smaller root becomes the root, so a component's
/// root is always its first label in raster order.
fn union(parent: &mut [u32], a: u32, b: u32) {
    let ra = find(parent, a);
    let rb = find(parent, b);
    if ra != rb {
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi as usize] = lo;
    }
}

/// Connected-component labelling of binary masks with 8-connectivity (two passes with a
/// union-find of provisional labels).
///
/// The extractor owns its buffers (label image, union-find, sums, output): after the
/// first frame of a given size, [`BlobExtractor::extract`] allocates nothing unless a
/// frame has more components than any before it.
#[derive(Debug, Clone, Default)]
pub struct BlobExtractor {
    labels: Vec<u32>,
    parent: Vec<u32>,
    remap: Vec<u32>,
    rank: Vec<u32>,
    acc: Vec<Accum>,
    blobs: Vec<Blob>,
    width: usize,
    height: usize,
}

impl BlobExtractor {
    /// An extractor with empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The blobs of a row-major mask (`mask[y * width + x]`, nonzero = skin), sorted by
    /// area, largest first; equal areas in the raster order of their first pixel (the
    /// topmost, then leftmost). Components smaller than `params.min_area` are dropped.
    ///
    /// Errors: zero width or height ([`Error::Empty`]); `mask.len() != width * height`
    /// ([`Error::DimensionMismatch`]); 2³² - 1 pixels or more
    /// ([`Error::InvalidParameter`]).
    pub fn extract(
        &mut self,
        mask: &[u8],
        width: usize,
        height: usize,
        params: &BlobParams,
    ) -> Result<&[Blob]> {
        if width == 0 || height == 0 {
            return Err(Error::Empty {
                what: "blob mask (zero width or height)",
            });
        }
        let n = width
            .checked_mul(height)
            .filter(|&n| n < u32::MAX as usize)
            .ok_or(Error::InvalidParameter {
                name: "blob mask width × height",
                value: width as f64 * height as f64,
                reason: "the mask must have fewer than 2^32 - 1 pixels",
            })?;
        if mask.len() != n {
            return Err(Error::DimensionMismatch {
                what: "blob mask length (width × height)",
                expected: n,
                got: mask.len(),
            });
        }
        self.width = width;
        self.height = height;
        self.labels.clear();
        self.labels.resize(n, 0);
        self.parent.clear();
        self.parent.push(0); // label 0: background

        // Pass 1: provisional labels. Of the already visited 8-neighbours W, NW, N, NE:
        // if N is skin, the others (when skin) are already joined to it (W was joined
        // to its NE = N, NW and NE are horizontal neighbours of N), so N's label is
        // taken as is. Otherwise W and NW are vertical neighbours (joined already), and
        // only NE may need a union with them.
        for y in 0..height {
            let row = y * width;
            for x in 0..width {
                let i = row + x;
                if mask[i] == 0 {
                    continue;
                }
                let west = if x > 0 { self.labels[i - 1] } else { 0 };
                let mut label = west;
                if y > 0 {
                    let up = i - width;
                    let north = self.labels[up];
                    if north != 0 {
                        label = north;
                    } else {
                        let nw = if x > 0 { self.labels[up - 1] } else { 0 };
                        let ne = if x + 1 < width {
                            self.labels[up + 1]
                        } else {
                            0
                        };
                        let left_side = if west != 0 { west } else { nw };
                        if ne != 0 {
                            if left_side != 0 {
                                union(&mut self.parent, left_side, ne);
                            }
                            label = ne;
                        } else {
                            label = left_side;
                        }
                    }
                }
                if label == 0 {
                    // At most one new label per pixel: fits u32 as n < 2^32 - 1.
                    label = self.parent.len() as u32;
                    self.parent.push(label);
                }
                self.labels[i] = label;
            }
        }

        // Resolve roots in label order (a root is smaller than its members), giving the
        // components compact indices in the raster order of their first pixels.
        let n_labels = self.parent.len();
        self.remap.clear();
        self.remap.resize(n_labels, 0);
        self.acc.clear();
        for l in 1..n_labels as u32 {
            let r = find(&mut self.parent, l);
            if r == l {
                self.remap[l as usize] = self.acc.len() as u32;
                self.acc.push(Accum::new(self.acc.len() as u32));
            } else {
                self.remap[l as usize] = self.remap[r as usize];
            }
        }
        let n_components = self.acc.len();

        // Pass 2: sums per component.
        for y in 0..height {
            let row = y * width;
            for x in 0..width {
                let l = self.labels[row + x];
                if l != 0 {
                    self.acc[self.remap[l as usize] as usize].add(x, y);
                }
            }
        }

        let min_area = params.min_area as u64;
        self.acc.retain(|a| a.area >= min_area);
        self.acc
            .sort_unstable_by(|a, b| b.area.cmp(&a.area).then(a.order.cmp(&b.order)));

        // Pass 3: label image with the output order (k + 1 for blobs[k], 0 otherwise).
        self.rank.clear();
        self.rank.resize(n_components, 0);
        for (k, a) in self.acc.iter().enumerate() {
            self.rank[a.order as usize] = k as u32 + 1;
        }
        for l in self.labels.iter_mut() {
            if *l != 0 {
                *l = self.rank[self.remap[*l as usize] as usize];
            }
        }

        self.blobs.clear();
        self.blobs.extend(self.acc.iter().map(Accum::blob));
        Ok(&self.blobs)
    }

    /// The blobs of the last [`BlobExtractor::extract`].
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }

    /// The label image of the last extraction, row-major: `k + 1` for a pixel of
    /// `blobs()[k]`, 0 for background and dropped specks.
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// `(width, height)` of the last extracted mask.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
}

// ---------------------------------------------------------------------------------------
// One-to-one assignment for small problems
// ---------------------------------------------------------------------------------------

/// One-to-one assignment of `rows` to `cols` for a row-major cost matrix whose
/// inadmissible entries are `f64::INFINITY` (admissible ones finite and ≥ 0).
///
/// Up to [`BRUTE_FORCE_MAX`] rows and columns: the lexicographic optimum, most pairs
/// first, then least total cost (exhaustive search with bounds; among equal optima the
/// first in the order "row 0 takes the lowest column first"). Larger: greedy, pairs in
/// increasing cost (ties by row, then column), each taken when both ends are free.
/// Output pairs are sorted by row.
fn assign_one_to_one(cost: &[f64], rows: usize, cols: usize, out: &mut Vec<(usize, usize)>) {
    out.clear();
    if rows == 0 || cols == 0 {
        return;
    }
    if rows <= BRUTE_FORCE_MAX && cols <= BRUTE_FORCE_MAX {
        let mut s = Search {
            cost,
            rows,
            cols,
            cur: [NONE; BRUTE_FORCE_MAX],
            best: [NONE; BRUTE_FORCE_MAX],
            best_count: 0,
            best_cost: 0.0,
        };
        s.dfs(0, 0, 0, 0.0);
        for (r, &c) in s.best.iter().enumerate().take(rows) {
            if c != NONE {
                out.push((r, c));
            }
        }
    } else {
        let mut cand: Vec<(f64, usize, usize)> = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                let v = cost[r * cols + c];
                if v.is_finite() {
                    cand.push((v, r, c));
                }
            }
        }
        cand.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
        let mut row_used = vec![false; rows];
        let mut col_used = vec![false; cols];
        for (_, r, c) in cand {
            if !row_used[r] && !col_used[c] {
                row_used[r] = true;
                col_used[c] = true;
                out.push((r, c));
            }
        }
        out.sort_unstable();
    }
}

const NONE: usize = usize::MAX;

struct Search<'a> {
    cost: &'a [f64],
    rows: usize,
    cols: usize,
    cur: [usize; BRUTE_FORCE_MAX],
    best: [usize; BRUTE_FORCE_MAX],
    best_count: usize,
    best_cost: f64,
}

impl Search<'_> {
    fn dfs(&mut self, r: usize, used: u32, count: usize, total: f64) {
        if r == self.rows {
            if count > self.best_count || (count == self.best_count && total < self.best_cost) {
                self.best_count = count;
                self.best_cost = total;
                self.best = self.cur;
            }
            return;
        }
        // Bound (costs are ≥ 0): stop when even matching every remaining row cannot
        // beat the best on count, or can only tie it on count at no lower cost.
        let reachable = count + (self.rows - r);
        if reachable < self.best_count || (reachable == self.best_count && total >= self.best_cost)
        {
            return;
        }
        for c in 0..self.cols {
            let v = self.cost[r * self.cols + c];
            if used & (1 << c) == 0 && v.is_finite() {
                self.cur[r] = c;
                self.dfs(r + 1, used | (1 << c), count + 1, total + v);
            }
        }
        self.cur[r] = NONE;
        self.dfs(r + 1, used, count, total);
    }
}

// ---------------------------------------------------------------------------------------
// Per-camera tracking
// ---------------------------------------------------------------------------------------

/// Settings of [`BlobTracker`]; checked by [`TrackerParams::check`] (called by
/// [`BlobTracker::new`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackerParams {
    /// Association gate (px): a detection farther than this from a track's predicted
    /// centroid cannot be its detection. Default 25 px.
    pub gate_px: f64,
    /// Growth of the gate per frame since the track's last own measurement (px/frame):
    /// the gate is `gate_px + gate_growth_px · unmeasured`. Default 5 px.
    pub gate_growth_px: f64,
    /// A track with no detection at all keeps its predicted state for up to this many
    /// consecutive frames and is deleted at the next one. Default 10 (0.4 s at 25 Hz).
    pub max_missed: usize,
    /// Velocity smoothing α ∈ (0, 1]: on a measurement `z` after `k` frames since the
    /// last one at `p`, `v ← (1 - α) v + α (z - p) / k`. The second measurement of a
    /// track sets `v = (z - p) / k` outright. 1 = no smoothing. Default 0.5.
    pub velocity_smoothing: f64,
    /// Relative tolerance of the merge area test: a blob is the merge of tracks whose
    /// areas sum to `A` when `|area - A| ≤ tol · A`; a track that was merged stays
    /// merged while its detection's area exceeds `(1 + tol)` times its own (and, alone
    /// in it, while the detection's box contains its prediction; see [`BlobTracker`]).
    /// Default 0.35.
    pub merge_area_tolerance: f64,
    /// Margin (px) added around a blob's bounding box in the merge containment test.
    /// Default 2 px.
    pub merge_margin_px: f64,
    /// A merge dominated by one track: when the other tracks of a merged blob have
    /// areas summing to at most this fraction of the largest track's area (a head
    /// touching a small skin-coloured patch of the background), the largest track is
    /// measured instead of merged, from the blob's moments minus the others' (their
    /// areas at their predicted centroids). With still partners, the largest track's
    /// area counts as at least what the blob leaves of them (a track that grew while
    /// merged; see [`BlobTracker`]). Default 0.25 (a hand in front of the face, 0.3–0.5
    /// of the head's area, stays a merge); 0 turns it off.
    pub merge_dominance: f64,
    /// Only a track with at least this many own measurements can join another track's
    /// detection as a merge (default 3): a track born of one noisy detection that coasts
    /// into a hand's blob is not an object the hand occludes.
    pub merge_min_hits: usize,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            gate_px: 25.0,
            gate_growth_px: 5.0,
            max_missed: 10,
            velocity_smoothing: 0.5,
            merge_area_tolerance: 0.35,
            merge_margin_px: 2.0,
            merge_dominance: 0.25,
            merge_min_hits: 3,
        }
    }
}

impl TrackerParams {
    /// [`Error::InvalidParameter`] unless the gate is finite and positive, its growth,
    /// the tolerance and the margin finite and ≥ 0, and the smoothing in (0, 1].
    pub fn check(&self) -> Result<()> {
        let finite_nonneg = |name, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                })
            }
        };
        if !(self.gate_px.is_finite() && self.gate_px > 0.0) {
            return Err(Error::InvalidParameter {
                name: "gate_px",
                value: self.gate_px,
                reason: "must be finite and positive",
            });
        }
        finite_nonneg("gate_growth_px", self.gate_growth_px)?;
        finite_nonneg("merge_area_tolerance", self.merge_area_tolerance)?;
        finite_nonneg("merge_margin_px", self.merge_margin_px)?;
        finite_nonneg("merge_dominance", self.merge_dominance)?;
        if !(self.velocity_smoothing > 0.0 && self.velocity_smoothing <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "velocity_smoothing",
                value: self.velocity_smoothing,
                reason: "must lie in (0, 1]",
            });
        }
        Ok(())
    }
}

/// Where a track's state in the current frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TrackState {
    /// Updated from its own detection ([`Track::blob`]).
    Measured,
    /// No detection (occluded or missed): the constant-velocity prediction.
    Predicted,
    /// Inside a blob that several tracks fell together into ([`Track::blob`]): the
    /// constant-velocity prediction, not the merged blob's centroid.
    Merged,
}

/// One tracked blob of one camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Track {
    /// Identity, unique within its tracker, increasing in creation order.
    pub id: u64,
    /// Source of this frame's state.
    pub state: TrackState,
    /// Centroid (px): the measured one when [`TrackState::Measured`], else predicted.
    pub position: Point2<f64>,
    /// Centroid velocity (px/frame).
    pub velocity: Vector2<f64>,
    /// Area (px) of the last own detection.
    pub area: f64,
    /// Bounding-box `(width, height)` (px) of the last own detection.
    pub size: Vector2<f64>,
    /// Index in this frame's blobs of its detection ([`TrackState::Measured`]) or of the
    /// blob it is merged into ([`TrackState::Merged`]); `None` when predicted.
    pub blob: Option<usize>,
    /// Frames since creation (0 in the frame it was created).
    pub age: usize,
    /// Number of own measurements.
    pub hits: usize,
    /// Consecutive frames without any detection (occlusion); deletion above
    /// [`TrackerParams::max_missed`]. A merge resets it: the merged blob is evidence.
    pub missed: usize,
    /// Consecutive frames without an own measurement (predicted or merged); the gate
    /// grows with it.
    pub unmeasured: usize,
    /// Centroid of the last own measurement (px).
    last_measured: Point2<f64>,
    /// The velocity as of the last own measurement (px/frame): not changed by the
    /// predictions and merges since.
    measured_velocity: Vector2<f64>,
}

impl Track {
    /// `true` when the state comes from the motion model (predicted or merged).
    pub fn is_predicted(&self) -> bool {
        self.state != TrackState::Measured
    }

    /// `true` when the track is inside a merged blob.
    pub fn is_merged(&self) -> bool {
        self.state == TrackState::Merged
    }

    /// Its observation for stereo matching: current centroid, last area and size.
    pub fn observation(&self) -> BlobObservation {
        BlobObservation {
            centroid: self.position,
            area: self.area,
            width: self.size.x,
            height: self.size.y,
        }
    }

    fn new(id: u64, blob: &Blob, index: usize) -> Self {
        Track {
            id,
            state: TrackState::Measured,
            position: blob.centroid,
            velocity: Vector2::zeros(),
            area: blob.area as f64,
            size: Vector2::new(blob.width() as f64, blob.height() as f64),
            blob: Some(index),
            age: 0,
            hits: 1,
            missed: 0,
            unmeasured: 0,
            last_measured: blob.centroid,
            measured_velocity: Vector2::zeros(),
        }
    }
}

/// A track moving at most this fast at its last own measurement (px/frame) is still
/// (a patch of the background), for the dominated-merge rule of [`BlobTracker`].
const STILL_PX_PER_FRAME: f64 = 0.5;

/// Multi-blob tracker of one camera with a constant-velocity model of each centroid.
///
/// Each [`BlobTracker::update`]:
///
/// 1. **Predict** every track: `x̂ = x + v`.
/// 2. **Associate** detections to tracks one-to-one by the distance from the predicted
///    centroid, inside the gate `gate_px + gate_growth_px · unmeasured`: the assignment
///    with the most pairs, then the least summed distance, searched exhaustively up to
///    [`BRUTE_FORCE_MAX`] tracks and detections, greedy by distance beyond.
/// 3. **Merges.** A track left without a detection (and with at least
///    `merge_min_hits` own measurements) joins the nearest detection within
///    its gate that is taken by other tracks when the detection's bounding box (grown by
///    `merge_margin_px`) contains its prediction and theirs, or when the detection's
///    area is within `merge_area_tolerance` of the sum of their areas (and larger than
///    `1 + merge_area_tolerance` times the largest of the others). All tracks of such
///    a blob become [`TrackState::Merged`] and keep their predicted states, so none of
///    them jumps onto the merged centroid, held inside the merged blob's box (grown by
///    the margin; the velocity component that would leave it is zeroed). A track that was merged in the previous frame
///    stays merged while its detection is larger than `(1 + merge_area_tolerance)` times
///    its own area (the partner may have left the gate meanwhile) and, when no other
///    track is in that detection, while the detection's box (grown by the margin)
///    contains its prediction: a blob that moves off a lone merged track (a hand
///    leaving a still patch of the background that it hides) is not its detection;
///    the track is then predicted and the blob starts a track of its own.
///    A merge dominated by one track (the others' areas sum to at most
///    `merge_dominance` of its own) is that track's measurement instead: centroid
///    `(A c − Σ a_k x̂_k) / (A − Σ a_k)` and area `A − Σ a_k` from the blob's area `A` and
///    centroid `c` and the others' areas `a_k` and predictions `x̂_k`; the blob as it is
///    when it exceeds the track's own last area by less than half of `Σ a_k` (the
///    others are hidden behind it, not in it). When the others were still at their
///    last own measurements (at most 0.5 px/frame: patches of the background), its
///    own area counts as at least `A − Σ a_k`: a track that grew while merged (a hand
///    coming over a small still patch and turning to show more skin) dominates once
///    the blob leaves more than `Σ a_k / merge_dominance` to it, and is then measured
///    from the blob as it is (it hides the patch); judged by its last own area it
///    would stay merged for good, since the blob keeps exceeding that area by the
///    sticky-merge margin. A moving partner (a hand in front of the face) may be the
///    one that grew, so its merge stays one.
/// 4. **Update** measured tracks: position = the detection's centroid, velocity
///    smoothed with `velocity_smoothing` (see [`TrackerParams`]), area and size from
///    the detection.
/// 5. **Occlusion.** Tracks with no detection are [`TrackState::Predicted`]; after more
///    than `max_missed` consecutive such frames they are deleted.
/// 6. **Birth.** Each detection taken by no track starts a new track (velocity 0).
#[derive(Debug, Clone)]
pub struct BlobTracker {
    params: TrackerParams,
    tracks: Vec<Track>,
    next_id: u64,
    predicted: Vec<Point2<f64>>,
    cost: Vec<f64>,
    pairs: Vec<(usize, usize)>,
    track_blob: Vec<Option<usize>>,
    merged_into: Vec<Option<usize>>,
    blob_taken: Vec<bool>,
    /// The detection (centroid, area) of a track that dominates its merge.
    dominant: Vec<Option<(Point2<f64>, f64)>>,
}

impl BlobTracker {
    /// A tracker with no tracks; fails with [`Error::InvalidParameter`] for bad settings.
    pub fn new(params: TrackerParams) -> Result<Self> {
        params.check()?;
        Ok(BlobTracker {
            params,
            tracks: Vec::new(),
            next_id: 0,
            predicted: Vec::new(),
            cost: Vec::new(),
            pairs: Vec::new(),
            track_blob: Vec::new(),
            merged_into: Vec::new(),
            blob_taken: Vec::new(),
            dominant: Vec::new(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// The current tracks, in creation order.
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The track with this id, if it still exists.
    pub fn track(&self, id: u64) -> Option<&Track> {
        self.tracks.iter().find(|t| t.id == id)
    }

    /// Drops all tracks (ids keep increasing).
    pub fn reset(&mut self) {
        self.tracks.clear();
    }

    /// Advances one frame with this frame's detections (see the type's documentation).
    ///
    /// Errors: a non-finite centroid ([`Error::NonFinite`], index of the blob); the
    /// tracks are then left unchanged.
    pub fn update(&mut self, blobs: &[Blob]) -> Result<()> {
        for (j, b) in blobs.iter().enumerate() {
            for v in [b.centroid.x, b.centroid.y] {
                if !v.is_finite() {
                    return Err(Error::NonFinite {
                        what: "blob centroid",
                        index: j,
                        value: v,
                    });
                }
            }
        }
        let p = self.params;
        let (n, m) = (self.tracks.len(), blobs.len());

        // 1. Predict.
        self.predicted.clear();
        self.predicted
            .extend(self.tracks.iter().map(|t| t.position + t.velocity));

        // 2. Gated distances and the one-to-one association.
        self.cost.clear();
        for (t, xp) in self.tracks.iter().zip(&self.predicted) {
            let gate = p.gate_px + p.gate_growth_px * t.unmeasured as f64;
            for b in blobs {
                let d = (b.centroid - xp).norm();
                self.cost.push(if d <= gate { d } else { f64::INFINITY });
            }
        }
        assign_one_to_one(&self.cost, n, m, &mut self.pairs);
        self.track_blob.clear();
        self.track_blob.resize(n, None);
        self.blob_taken.clear();
        self.blob_taken.resize(m, false);
        for &(i, j) in &self.pairs {
            self.track_blob[i] = Some(j);
            self.blob_taken[j] = true;
        }

        // 3. Merges: sticky ones first, then unmatched tracks joining taken blobs.
        self.merged_into.clear();
        self.merged_into.resize(n, None);
        for &(i, j) in &self.pairs {
            let t = &self.tracks[i];
            if t.state == TrackState::Merged
                && blobs[j].area as f64 > (1.0 + p.merge_area_tolerance) * t.area
            {
                self.merged_into[i] = Some(j);
            }
        }
        for i in 0..n {
            if self.track_blob[i].is_some() || self.tracks[i].hits < p.merge_min_hits {
                continue;
            }
            let gate = p.gate_px + p.gate_growth_px * self.tracks[i].unmeasured as f64;
            let xp = self.predicted[i];
            let mut best: Option<(f64, usize)> = None;
            for (j, b) in blobs.iter().enumerate() {
                if !self.blob_taken[j] {
                    continue;
                }
                let d = (b.centroid - xp).norm();
                if !(d <= gate) || best.is_some_and(|(bd, _)| bd <= d) {
                    continue;
                }
                // The tracks already in blob j: its associated track and earlier joiners.
                let mut area_sum = self.tracks[i].area;
                let mut area_max: f64 = 0.0;
                let mut all_inside = b.bbox_contains(&xp, p.merge_margin_px);
                for k in 0..n {
                    if k != i && (self.track_blob[k] == Some(j) || self.merged_into[k] == Some(j)) {
                        area_sum += self.tracks[k].area;
                        area_max = area_max.max(self.tracks[k].area);
                        all_inside &= b.bbox_contains(&self.predicted[k], p.merge_margin_px);
                    }
                }
                // Area ≈ the sum, and clearly larger than the blob's tracks were alone (else
                // a small track vanishing next to a large unchanged blob would "merge").
                let tol = p.merge_area_tolerance;
                let a = b.area as f64;
                let area_fits =
                    (a - area_sum).abs() <= tol * area_sum && a > (1.0 + tol) * area_max;
                if all_inside || area_fits {
                    best = Some((d, j));
                }
            }
            if let Some((_, j)) = best {
                self.merged_into[i] = Some(j);
                for k in 0..n {
                    if self.track_blob[k] == Some(j) {
                        self.merged_into[k] = Some(j);
                    }
                }
            }
        }

        // A sticky merge alone in its blob ends when the blob's box has moved off the
        // track's prediction: the track is hidden (predicted), and the blob is left to
        // a track of its own. Held at the box's edge instead, a still patch of the
        // background that a hand had passed over was dragged along with the hand's
        // blob for good, and no track was born for the hand.
        for i in 0..n {
            let Some(j) = self.merged_into[i] else {
                continue;
            };
            let partner = (0..n).any(|k| {
                k != i && (self.merged_into[k] == Some(j) || self.track_blob[k] == Some(j))
            });
            if !partner
                && self.track_blob[i] == Some(j)
                && !blobs[j].bbox_contains(&self.predicted[i], p.merge_margin_px)
            {
                self.merged_into[i] = None;
                self.track_blob[i] = None;
                self.blob_taken[j] = false;
            }
        }

        // 3b. Merges dominated by one track: it is measured from the blob minus the
        // others.
        self.dominant.clear();
        self.dominant.resize(n, None);
        for (j, b) in blobs.iter().enumerate() {
            let members = || (0..n).filter(|&k| self.merged_into[k] == Some(j));
            let Some(top) = members().reduce(|a, k| {
                if self.tracks[k].area > self.tracks[a].area {
                    k
                } else {
                    a
                }
            }) else {
                continue;
            };
            let (mut others_area, mut others_moment) = (0.0, nalgebra::Vector2::zeros());
            for k in members().filter(|&k| k != top) {
                others_area += self.tracks[k].area;
                others_moment += self.predicted[k].coords * self.tracks[k].area;
            }
            let (a, rest) = (b.area as f64, b.area as f64 - others_area);
            let top_area = self.tracks[top].area;
            // With still partners only, the top track is at least what the blob leaves
            // of them: a hand that grows while it is merged (coming towards the cameras
            // over a small still patch of the background, which it then hides) is not
            // judged by its area before the merge, and is measured from the whole blob.
            // A moving partner (a hand in front of the face) may be what grew.
            let still = members()
                .filter(|&k| k != top)
                .all(|k| self.tracks[k].measured_velocity.norm() <= STILL_PX_PER_FRAME);
            let grew = still && others_area > p.merge_dominance * top_area;
            let grown = if still { top_area.max(rest) } else { top_area };
            if others_area > 0.0 && others_area <= p.merge_dominance * grown && rest > 0.5 * a {
                // Subtract the others only if the blob is large enough to hold them (a
                // partner that went behind the top one is not in the blob).
                let detection = if !grew && a - top_area >= 0.5 * others_area {
                    (
                        Point2::from((b.centroid.coords * a - others_moment) / rest),
                        rest,
                    )
                } else {
                    (b.centroid, a)
                };
                self.dominant[top] = Some(detection);
                self.merged_into[top] = None;
                self.track_blob[top] = Some(j);
            }
        }

        // 4.–5. State updates.
        let alpha = p.velocity_smoothing;
        for (i, t) in self.tracks.iter_mut().enumerate() {
            t.age += 1;
            let xp = self.predicted[i];
            if let Some(j) = self.merged_into[i] {
                t.state = TrackState::Merged;
                // The merged blob bounds the track: a prediction that leaves its box is
                // held at the box's edge and stops moving that way.
                let (x0, y0, x1, y1) = blobs[j].bbox;
                let m = 0.5 + p.merge_margin_px;
                let held = Point2::new(
                    xp.x.clamp(x0 as f64 - m, x1 as f64 + m),
                    xp.y.clamp(y0 as f64 - m, y1 as f64 + m),
                );
                if held.x != xp.x {
                    t.velocity.x = 0.0;
                }
                if held.y != xp.y {
                    t.velocity.y = 0.0;
                }
                t.position = held;
                t.blob = Some(j);
                t.missed = 0;
                t.unmeasured += 1;
            } else if let Some(j) = self.track_blob[i] {
                let b = &blobs[j];
                let (centroid, area) = self.dominant[i].unwrap_or((b.centroid, b.area as f64));
                let frames = (t.unmeasured + 1) as f64;
                let v_obs = (centroid - t.last_measured) / frames;
                t.velocity = if t.hits == 1 {
                    v_obs
                } else {
                    t.velocity * (1.0 - alpha) + v_obs * alpha
                };
                t.measured_velocity = t.velocity;
                t.state = TrackState::Measured;
                t.position = centroid;
                t.last_measured = centroid;
                t.area = area;
                t.size = Vector2::new(b.width() as f64, b.height() as f64);
                t.blob = Some(j);
                t.hits += 1;
                t.missed = 0;
                t.unmeasured = 0;
            } else {
                t.state = TrackState::Predicted;
                t.position = xp;
                t.blob = None;
                t.missed += 1;
                t.unmeasured += 1;
            }
        }
        let max_missed = p.max_missed;
        self.tracks.retain(|t| t.missed <= max_missed);

        // 6. Births.
        for (j, b) in blobs.iter().enumerate() {
            if !self.blob_taken[j] {
                self.tracks.push(Track::new(self.next_id, b, j));
                self.next_id += 1;
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------
// Identity
// ---------------------------------------------------------------------------------------

/// The three natural markers, in the order of the paper's `c_1, c_2, c_3` (§III-D).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BodyPart {
    /// The person's left hand (`c_1`).
    LeftHand = 0,
    /// The person's right hand (`c_2`).
    RightHand = 1,
    /// The head (`c_3`).
    Head = 2,
}

impl BodyPart {
    /// All parts in index order.
    pub const ALL: [BodyPart; 3] = [BodyPart::LeftHand, BodyPart::RightHand, BodyPart::Head];

    /// Index 0, 1, 2 into `[Option<Point3<f64>>; 3]` and `[usize; 3]` results.
    pub fn index(self) -> usize {
        self as usize
    }
}

/// Which candidates are `[left hand, right hand, head]` (indices into `candidates`), for
/// initialisation: of the three largest candidates (equal areas by index), the head is
/// the highest in the image (smallest centroid y); of the other two, the one further
/// right in the image (larger x) is the person's **left** hand, because the person faces
/// the camera, so their left appears on the image's right. `None` with fewer than three
/// candidates.
pub fn assign_head_and_hands(candidates: &[BlobObservation]) -> Option<[usize; 3]> {
    if candidates.len() < 3 {
        return None;
    }
    let mut top = [NONE; 3];
    for (i, c) in candidates.iter().enumerate() {
        // Insert into the three largest, keeping earlier indices first among equals.
        let mut k = 3;
        while k > 0 && (top[k - 1] == NONE || candidates[top[k - 1]].area < c.area) {
            k -= 1;
        }
        if k < 3 {
            for s in (k + 1..3).rev() {
                top[s] = top[s - 1];
            }
            top[k] = i;
        }
    }
    let head_slot = (0..3).min_by(|&a, &b| {
        candidates[top[a]]
            .centroid
            .y
            .total_cmp(&candidates[top[b]].centroid.y)
            .then(top[a].cmp(&top[b]))
    })?;
    let head = top[head_slot];
    let mut hands = top.iter().copied().filter(|&i| i != head);
    let (a, b) = (hands.next()?, hands.next()?);
    let (left, right) = if candidates[a].centroid.x >= candidates[b].centroid.x {
        (a, b)
    } else {
        (b, a)
    };
    Some([left, right, head])
}

/// As [`assign_head_and_hands`], with the candidates' triangulated points: of all
/// triples (head, two hands) whose hands lie within `max_reach_m` of the head in 3-D
/// and whose head blob is at least half as large as either hand blob, the one of largest total area (ties: the lowest
/// indices). This rejects skin-coloured objects of the room that match in stereo but
/// cannot belong to the person. Left and right as in [`assign_head_and_hands`]. `None`
/// without a valid triple, or if `points` and `candidates` differ in length.
pub fn assign_head_and_hands_3d(
    candidates: &[BlobObservation],
    points: &[Point3<f64>],
    max_reach_m: f64,
) -> Option<[usize; 3]> {
    assign_head_and_hands_with(
        candidates,
        points,
        None,
        &PersonPrior {
            max_reach_m,
            head_height_m: None,
            min_hand_to_head_area: 0.0,
            max_hand_to_head_area: 2.0,
            min_shirt_fraction: 0.0,
            max_hand_behind_head_m: f64::INFINITY,
        },
    )
}

/// What a triple of blobs must satisfy to be taken for a person's head and hands
/// ([`assign_head_and_hands_with`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PersonPrior {
    /// Both hands within this distance (m) of the head. Default 1.05 m: from the head's
    /// centre to the shoulder about 0.3 m and from the shoulder to the palm about
    /// 0.65 m on an adult, plus the depth noise of triangulated blob centroids (3–6 cm
    /// RMS at 2.4 m with an 11 cm baseline and f = 270 px; one pixel of disparity is
    /// about 20 cm of depth there).
    pub max_reach_m: f64,
    /// The head's height range above the floor (world z, m), or `None` for any.
    /// Default 1.0–2.1 m: a seated or standing adult.
    pub head_height_m: Option<(f64, f64)>,
    /// Each hand blob's area, scaled to the head's distance from the camera
    /// (`A_hand · (r_hand / r_head)²`), at least this fraction of the head blob's area.
    /// Default 0.08: a hand covers 15–40 % of a head's pixels at the same distance;
    /// specks of the room's clutter are smaller.
    pub min_hand_to_head_area: f64,
    /// … and at most this fraction. Default 0.5: skin-coloured objects of the room
    /// that are as large as a face (posters, furniture) are rejected, even when they
    /// lie far behind the person and look small.
    pub max_hand_to_head_area: f64,
    /// With a foreground mask ([`StereoBlobTracker::update_with_foreground`]): the
    /// smallest fraction of shirt pixels next to a blob for it to be taken for the head
    /// (below it) or a hand (around it) at (re-)acquisition. Default 0.04: a hand
    /// hanging beside the body shows only a little of its sleeve.
    pub min_shirt_fraction: f64,
    /// With the stereo geometry: a hand at most this far (m) behind the head along the
    /// head's viewing ray, plus the depth of one pixel of disparity at the head's range
    /// (`r² / (f b)`). Default 0.5 m: a person facing the cameras, an arm swung back;
    /// skin-coloured objects on the wall behind the person are rejected.
    pub max_hand_behind_head_m: f64,
}

impl Default for PersonPrior {
    fn default() -> Self {
        Self {
            max_reach_m: 1.05,
            head_height_m: Some((1.0, 2.1)),
            min_hand_to_head_area: 0.08,
            max_hand_to_head_area: 0.5,
            min_shirt_fraction: 0.04,
            max_hand_behind_head_m: 0.5,
        }
    }
}

impl PersonPrior {
    /// Whether a hand at `hand` may belong to the head at `head`: within
    /// [`PersonPrior::max_reach_m`] and, with the stereo rig, not more than
    /// [`PersonPrior::max_hand_behind_head_m`] (plus one pixel of disparity's depth at
    /// the head's range) behind the head along its viewing ray from the left camera.
    pub fn hand_reach_ok(
        &self,
        hand: &Point3<f64>,
        head: &Point3<f64>,
        rig: Option<&StereoRig>,
    ) -> bool {
        if (hand - head).norm() > self.max_reach_m {
            return false;
        }
        let Some(rig) = rig else {
            return true;
        };
        let centre = rig.left().centre();
        let Some(ray) = (head - centre).try_normalize(1e-9) else {
            return true;
        };
        let range = (head - centre).norm();
        let fb = rig.left().intrinsics().focal().0 * rig.baseline();
        let slack = if fb > 0.0 { range * range / fb } else { 0.0 };
        (hand - head).dot(&ray) <= self.max_hand_behind_head_m + slack
    }

    /// Whether a hand blob of `hand_area` px at `hand_point` has a plausible size next to
    /// a head blob of `head_area` px at `head_point`, both seen from `camera_centre`
    /// ([`PersonPrior::min_hand_to_head_area`], [`PersonPrior::max_hand_to_head_area`]);
    /// without a camera centre the areas are compared as they are.
    pub fn hand_size_ok(
        &self,
        hand_area: f64,
        hand_point: &Point3<f64>,
        head_area: f64,
        head_point: &Point3<f64>,
        camera_centre: Option<&Point3<f64>>,
    ) -> bool {
        let scale = camera_centre.map_or(1.0, |c| {
            ((hand_point - c).norm() / (head_point - c).norm()).powi(2)
        });
        let scaled = hand_area * scale;
        scaled >= self.min_hand_to_head_area * head_area
            && scaled <= self.max_hand_to_head_area * head_area
    }
}

/// As [`assign_head_and_hands_3d`] with every condition of a [`PersonPrior`]: hands
/// within reach of the head and not far behind it ([`PersonPrior::hand_reach_ok`]), the
/// head within its height range, each hand's size relative to the head's
/// ([`PersonPrior::hand_size_ok`], seen from the rig's left camera; without a rig the
/// areas are compared as they are and the depth test is skipped).
/// Of the admissible triples the one of largest total area (ties: the lowest indices).
pub fn assign_head_and_hands_with(
    candidates: &[BlobObservation],
    points: &[Point3<f64>],
    rig: Option<&StereoRig>,
    prior: &PersonPrior,
) -> Option<[usize; 3]> {
    assign_filtered(candidates, points, rig, prior, |_, _| true)
}

/// [`assign_head_and_hands_with`] where `allowed(k, head)` also has to hold for
/// candidate `k` as the head (`true`) or as a hand (`false`).
fn assign_filtered(
    candidates: &[BlobObservation],
    points: &[Point3<f64>],
    rig: Option<&StereoRig>,
    prior: &PersonPrior,
    allowed: impl Fn(usize, bool) -> bool,
) -> Option<[usize; 3]> {
    let n = candidates.len();
    if n < 3 || points.len() != n {
        return None;
    }
    let centre = rig.map(|r| r.left().centre());
    let mut best: Option<(f64, [usize; 3])> = None;
    for h in 0..n {
        if !allowed(h, true) {
            continue;
        }
        if let Some((lo, hi)) = prior.head_height_m {
            if !(lo..=hi).contains(&points[h].z) {
                continue;
            }
        }
        let ch = &candidates[h];
        let hand_ok = |k: usize| {
            allowed(k, false)
                && prior.hand_reach_ok(&points[k], &points[h], rig)
                && prior.hand_size_ok(
                    candidates[k].area,
                    &points[k],
                    ch.area,
                    &points[h],
                    centre.as_ref(),
                )
        };
        for a in 0..n {
            if a == h || !hand_ok(a) {
                continue;
            }
            for b in a + 1..n {
                if b == h || !hand_ok(b) {
                    continue;
                }
                let (ca, cb) = (&candidates[a], &candidates[b]);
                let score = ch.area + ca.area + cb.area;
                if best.is_none_or(|(s, _)| score > s) {
                    let (left, right) = if ca.centroid.x >= cb.centroid.x {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    best = Some((score, [left, right, h]));
                }
            }
        }
    }
    best.map(|(_, parts)| parts)
}

// ---------------------------------------------------------------------------------------
// Stereo matching and triangulation
// ---------------------------------------------------------------------------------------

/// What stereo matching needs of a blob of one view: centroid (observed pixel), area
/// and bounding-box size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BlobObservation {
    /// Centroid, observed (distorted) pixel coordinates.
    pub centroid: Point2<f64>,
    /// Area (px, > 0).
    pub area: f64,
    /// Bounding-box width (px, > 0).
    pub width: f64,
    /// Bounding-box height (px, > 0).
    pub height: f64,
}

impl From<&Blob> for BlobObservation {
    fn from(b: &Blob) -> Self {
        BlobObservation {
            centroid: b.centroid,
            area: b.area as f64,
            width: b.width() as f64,
            height: b.height() as f64,
        }
    }
}

impl From<&Track> for BlobObservation {
    fn from(t: &Track) -> Self {
        t.observation()
    }
}

impl BlobObservation {
    fn check(&self, index: usize, what: &'static str) -> Result<()> {
        for v in [
            self.centroid.x,
            self.centroid.y,
            self.area,
            self.width,
            self.height,
        ] {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    what,
                    index,
                    value: v,
                });
            }
        }
        if !(self.area > 0.0 && self.width > 0.0 && self.height > 0.0) {
            return Err(Error::Degenerate {
                what,
                reason: "area and bounding-box size must be positive",
            });
        }
        Ok(())
    }
}

/// Settings of [`match_stereo`]; checked by [`StereoMatchParams::check`].
///
/// The cost of an admissible pair is
/// `epipolar_weight · d / max_epipolar_px + area_weight · |A_l - A_r| / max(A_l, A_r)
/// + aspect_weight · |ln(r_l / r_r)|`, with `d` the distance (px) of the right centroid
/// from the epipolar line of the left one and `r = height / width` the aspect ratios.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoMatchParams {
    /// Gate on the epipolar distance (px). Default 3 px.
    pub max_epipolar_px: f64,
    /// Gate on the area ratio larger / smaller (≥ 1; may be infinite). Default 2.
    pub max_area_ratio: f64,
    /// Weight of the normalised epipolar distance. Default 1.
    pub epipolar_weight: f64,
    /// Weight of the relative area difference. Default 1.
    pub area_weight: f64,
    /// Weight of the log aspect-ratio difference. Default 1.
    pub aspect_weight: f64,
    /// Gate on the triangulated point's distance from the left camera (m): the working
    /// range of the head. Default 0.4–8 m. Two hands at the same image rows can be
    /// crossed (left hand of one view with the right hand of the other); that pair
    /// triangulates far in front of the person, often within a few decimetres of the
    /// cameras, and this gate rejects it.
    pub depth_range_m: (f64, f64),
}

impl Default for StereoMatchParams {
    fn default() -> Self {
        StereoMatchParams {
            max_epipolar_px: 3.0,
            max_area_ratio: 2.0,
            epipolar_weight: 1.0,
            area_weight: 1.0,
            aspect_weight: 1.0,
            depth_range_m: (0.4, 8.0),
        }
    }
}

impl StereoMatchParams {
    /// [`Error::InvalidParameter`] unless the epipolar gate is finite and positive, the
    /// area-ratio gate ≥ 1 (infinity allowed) and the weights finite and ≥ 0.
    pub fn check(&self) -> Result<()> {
        if !(self.max_epipolar_px.is_finite() && self.max_epipolar_px > 0.0) {
            return Err(Error::InvalidParameter {
                name: "max_epipolar_px",
                value: self.max_epipolar_px,
                reason: "must be finite and positive",
            });
        }
        if !(self.max_area_ratio >= 1.0) {
            return Err(Error::InvalidParameter {
                name: "max_area_ratio",
                value: self.max_area_ratio,
                reason: "must be at least 1",
            });
        }
        for (name, v) in [
            ("epipolar_weight", self.epipolar_weight),
            ("area_weight", self.area_weight),
            ("aspect_weight", self.aspect_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        let (lo, hi) = self.depth_range_m;
        if !(lo >= 0.0 && lo <= hi && !lo.is_nan()) {
            return Err(Error::InvalidParameter {
                name: "depth_range_m",
                value: lo,
                reason: "must be a range 0 <= low <= high",
            });
        }
        Ok(())
    }
}

/// The matching cost of a left and a right blob, `None` when a gate rejects the pair:
/// epipolar distance above `max_epipolar_px`, area ratio above `max_area_ratio`, a
/// triangulation that fails (parallel rays, a point behind either camera — a pair with
/// the wrong sign of disparity), or a point outside `depth_range_m`. Observations are assumed valid (see [`match_stereo`]).
pub fn stereo_cost(
    left: &BlobObservation,
    right: &BlobObservation,
    rig: &StereoRig,
    params: &StereoMatchParams,
) -> Option<f64> {
    let ratio = left.area.max(right.area) / left.area.min(right.area);
    if !(ratio <= params.max_area_ratio) {
        return None;
    }
    let pl = rig.left().ideal_from_observed(left.centroid).ok()?;
    let pr = rig.right().ideal_from_observed(right.centroid).ok()?;
    let d = rig.epipolar_distance(&pl, &pr).ok()?;
    if !(d <= params.max_epipolar_px) {
        return None;
    }
    let p = triangulate(rig, &left.centroid, &right.centroid).ok()?;
    let range = (p - rig.left().centre()).norm();
    if !(range >= params.depth_range_m.0 && range <= params.depth_range_m.1) {
        return None;
    }
    let area = (left.area - right.area).abs() / left.area.max(right.area);
    let aspect = ((left.height / left.width) / (right.height / right.width))
        .ln()
        .abs();
    let c = params.epipolar_weight * d / params.max_epipolar_px
        + params.area_weight * area
        + params.aspect_weight * aspect;
    c.is_finite().then_some(c)
}

/// One-to-one matches `(left index, right index)` between the blobs of the two views,
/// sorted by left index, with the costs and gates of [`stereo_cost`].
///
/// Up to [`BRUTE_FORCE_MAX`] blobs per view the assignment is the lexicographic optimum
/// (most pairs, then least total cost) by exhaustive search; with more it is greedy in
/// increasing cost. Blobs without an admissible partner — background regions seen in one
/// view or off the epipolar line — stay unmatched.
///
/// Errors: bad settings ([`Error::InvalidParameter`]); a non-finite observation
/// ([`Error::NonFinite`]) or one with non-positive area or size ([`Error::Degenerate`]).
pub fn match_stereo(
    left: &[BlobObservation],
    right: &[BlobObservation],
    rig: &StereoRig,
    params: &StereoMatchParams,
) -> Result<Vec<(usize, usize)>> {
    params.check()?;
    for (i, o) in left.iter().enumerate() {
        o.check(i, "left blob observation")?;
    }
    for (i, o) in right.iter().enumerate() {
        o.check(i, "right blob observation")?;
    }
    let mut cost = Vec::with_capacity(left.len() * right.len());
    for l in left {
        for r in right {
            cost.push(stereo_cost(l, r, rig, params).unwrap_or(f64::INFINITY));
        }
    }
    let mut pairs = Vec::new();
    assign_one_to_one(&cost, left.len(), right.len(), &mut pairs);
    Ok(pairs)
}

/// The world point (m) of a pair of matched centroids (observed pixels): both are
/// undistorted to ideal pixels and triangulated by
/// [`StereoRig::triangulate_midpoint`].
///
/// Errors: those of oac-core ([`Error::Core`]: non-finite pixels, parallel rays, a ray
/// parameter behind a camera); a midpoint not in front of both cameras
/// ([`Error::Degenerate`]).
pub fn triangulate(
    rig: &StereoRig,
    left_centroid: &Point2<f64>,
    right_centroid: &Point2<f64>,
) -> Result<Point3<f64>> {
    let pl = rig.left().ideal_from_observed(*left_centroid)?;
    let pr = rig.right().ideal_from_observed(*right_centroid)?;
    let p = rig.triangulate_midpoint(&pl, &pr)?;
    for cam in [rig.left(), rig.right()] {
        if !(cam.camera_from_world(&p)?.z > 0.0) {
            return Err(Error::Degenerate {
                what: "triangulated blob centroid",
                reason: "the point is not in front of both cameras",
            });
        }
    }
    Ok(p)
}

/// Largest search radius (px) of [`silhouette_disparity`] (and
/// [`StereoBlobParams::disparity_search_px`]).
pub const MAX_DISPARITY_SEARCH_PX: usize = 64;

/// The disparity (px, `u_L - u_R` on a rectified rig) at which the silhouettes of one
/// blob in each view agree best, to sub-pixel precision; `None` when the best agreement
/// lies at (or runs into) either end of the search range.
///
/// The blobs are `left_label` of `left_labels` and `right_label` of `right_labels`
/// (label images of [`BlobExtractor::labels`], both `width × height`, row-major), with
/// bounding boxes `left_bbox`, `right_bbox` (`(x0, y0, x1, y1)`, inclusive, as
/// [`Blob::bbox`]). For each integer shift `d` within `radius_px` of `around_px` (the
/// centroids' disparity, say) the cost is the number of pixels on which the left
/// silhouette and the right one shifted by `d` disagree (the area of their symmetric
/// difference), counted over the union of the boxes; right pixels that a shift moves
/// out of the image count as disagreeing. Rows are compared with the same rows, as on
/// a rectified rig ([`StereoRig::is_rectified`]). The symmetric difference of a shape
/// and its copy shifted by `s` grows like `|s|` for small `s`, so the sub-pixel offset
/// of a strict minimum `c₀` between its neighbours `c₋`, `c₊` is the equiangular (V)
/// fit `(c₋ - c₊) / (2 (max(c₋, c₊) - c₀))`; a minimum shared by consecutive shifts (a
/// silhouette narrower than the other in every row fits anywhere inside it) gives
/// their middle.
///
/// Unlike the difference of centroids, the result hardly moves with a few pixels that
/// one view sees and the other does not (a thumb, a rim of shading): they add to every
/// shift's cost alike, except to the shifts at which the other silhouette covers them.
///
/// Allocates nothing; costs `(2 radius + 1) × rows × columns` of the boxes.
///
/// Errors: label images that are not `width × height` ([`Error::DimensionMismatch`]);
/// a box outside the image or with `x1 < x0` or `y1 < y0`, a non-finite `around_px` or
/// one beyond `width + height`, or `radius_px` above [`MAX_DISPARITY_SEARCH_PX`]
/// ([`Error::InvalidParameter`]).
#[allow(clippy::too_many_arguments)]
pub fn silhouette_disparity(
    left_labels: &[u32],
    left_label: u32,
    left_bbox: (usize, usize, usize, usize),
    right_labels: &[u32],
    right_label: u32,
    right_bbox: (usize, usize, usize, usize),
    width: usize,
    height: usize,
    around_px: f64,
    radius_px: usize,
) -> Result<Option<f64>> {
    let n_pixels = width.checked_mul(height).ok_or(Error::InvalidParameter {
        name: "width × height",
        value: width as f64 * height as f64,
        reason: "overflows usize",
    })?;
    for (what, labels) in [
        ("left label image (width × height)", left_labels),
        ("right label image (width × height)", right_labels),
    ] {
        if labels.len() != n_pixels {
            return Err(Error::DimensionMismatch {
                what,
                expected: n_pixels,
                got: labels.len(),
            });
        }
    }
    for (name, (x0, y0, x1, y1)) in [("left_bbox", left_bbox), ("right_bbox", right_bbox)] {
        let bad = if x1 >= width || x0 > x1 {
            Some(x1)
        } else if y1 >= height || y0 > y1 {
            Some(y1)
        } else {
            None
        };
        if let Some(v) = bad {
            return Err(Error::InvalidParameter {
                name,
                value: v as f64,
                reason: "the box must satisfy x0 <= x1 < width and y0 <= y1 < height",
            });
        }
    }
    if !(around_px.is_finite() && around_px.abs() <= (width + height) as f64) {
        return Err(Error::InvalidParameter {
            name: "around_px",
            value: around_px,
            reason: "must be finite and within the image's width + height",
        });
    }
    if radius_px > MAX_DISPARITY_SEARCH_PX {
        return Err(Error::InvalidParameter {
            name: "radius_px",
            value: radius_px as f64,
            reason: "must be at most MAX_DISPARITY_SEARCH_PX (64)",
        });
    }
    let (y0, y1) = (left_bbox.1.min(right_bbox.1), left_bbox.3.max(right_bbox.3));
    let r = radius_px as i64;
    let first = around_px.round() as i64 - r;
    let cost = |d: i64| -> u64 {
        // Left columns covered by the left box or the right box shifted by d.
        let lo = (left_bbox.0 as i64).min(right_bbox.0 as i64 + d).max(0);
        let hi = (left_bbox.2 as i64)
            .max(right_bbox.2 as i64 + d)
            .min(width as i64 - 1);
        let mut n = 0;
        for y in y0..=y1 {
            let row = y * width;
            for x in lo..=hi {
                let in_left = left_labels[row + x as usize] == left_label;
                let xr = x - d;
                let in_right = (0..width as i64).contains(&xr)
                    && right_labels[row + xr as usize] == right_label;
                n += u64::from(in_left != in_right);
            }
            for xr in right_bbox.0..=right_bbox.2 {
                let x = xr as i64 + d;
                if !(0..width as i64).contains(&x) && right_labels[row + xr] == right_label {
                    n += 1;
                }
            }
        }
        n
    };
    let mut costs = [0u64; 2 * MAX_DISPARITY_SEARCH_PX + 1];
    let costs = &mut costs[..2 * radius_px + 1];
    for (k, c) in costs.iter_mut().enumerate() {
        *c = cost(first + k as i64);
    }
    // The first minimum and the run of equal costs that follows it.
    let best = costs.iter().copied().min().unwrap_or(u64::MAX);
    let Some(lo) = costs.iter().position(|&c| c == best) else {
        return Ok(None);
    };
    let hi = lo + costs[lo..].iter().take_while(|&&c| c == best).count() - 1;
    if lo == 0 || hi == costs.len() - 1 {
        return Ok(None); // at an end of the range
    }
    let at = |k: usize| first as f64 + k as f64;
    if hi > lo {
        return Ok(Some(0.5 * (at(lo) + at(hi))));
    }
    // A strict minimum: both neighbours are larger.
    let (cm, cp) = (costs[lo - 1], costs[lo + 1]);
    let rise = cm.max(cp) - best;
    Ok(Some(at(lo) + (cm as f64 - cp as f64) / (2.0 * rise as f64)))
}

// ---------------------------------------------------------------------------------------
// The stereo pipeline
// ---------------------------------------------------------------------------------------

/// Settings of [`StereoBlobTracker`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoBlobParams {
    /// Blob extraction (for [`StereoBlobTracker::update_masks`]).
    pub blob: BlobParams,
    /// Per-camera tracking.
    pub tracker: TrackerParams,
    /// Left/right matching.
    pub stereo: StereoMatchParams,
    /// Also match and triangulate tracks that are predicted or merged in this frame, as
    /// the paper propagates them (default `true`); `false`: measured tracks only.
    pub use_predicted: bool,
    /// … a predicted track (no detection at all) for at most this many frames in a row
    /// (default 3, 0.12 s at 25 Hz): the constant-velocity prediction of a hand that
    /// swung behind the body drifts off by the hand's speed every frame (up to 15 cm at
    /// 25 Hz). Merged tracks stay usable: the merged blob bounds them.
    pub max_predicted_frames: usize,
    /// A body part whose two tracks are both lost is re-acquired by the unassigned
    /// stereo pair nearest to its last 3-D position within this distance (m). Default
    /// 0.25 m.
    pub reacquire_gate_m: f64,
    /// A part's triangulated position may move at most this far (m) per frame from its
    /// last accepted position; a pair beyond it gives no position this frame (the
    /// paper's `c_i = 0`). Default 0.35 m: a hand at 3 m/s moves 0.12 m per frame at
    /// 25 Hz, and one pixel of disparity is about 0.2 m of depth at 2.4 m with an 11 cm
    /// baseline and f = 270 px.
    pub max_jump_m: f64,
    /// A part whose tracks give no accepted position for this many frames in a row is
    /// released and re-acquired like a lost one (default 4, 0.16 s at 25 Hz): its
    /// tracks have most likely followed a distractor.
    pub release_after_frames: usize,
    /// What a triple of blobs must satisfy at (re-)initialisation to be taken for the
    /// head and hands ([`assign_head_and_hands_with`]).
    pub person: PersonPrior,
    /// Gate (m) of re-acquisition at an expected position
    /// ([`StereoBlobTracker::set_expected`]): a vacant part takes the unassigned pair
    /// nearest its expected position within this distance (and the person prior).
    /// Default 0.2 m.
    pub expected_gate_m: f64,
    /// Search radius (px, at most [`MAX_DISPARITY_SEARCH_PX`]) of
    /// [`silhouette_disparity`] around the centroid disparity of a pair of tracks that
    /// are both measured (default 3: the centroids were at most about 1 px off on the
    /// demo's scenes). The pair's depth then comes from the silhouettes' disparity. The
    /// centroids are triangulated, as the paper does, with `0`; for pairs with a
    /// predicted or merged track; on a rig that is not
    /// [`StereoRig::is_rectified`]; for blobs given to
    /// [`StereoBlobTracker::update_blobs`] without their label images; and where the
    /// search finds no minimum inside its range or the point falls outside
    /// [`StereoMatchParams::depth_range_m`].
    pub disparity_search_px: usize,
}

impl Default for StereoBlobParams {
    fn default() -> Self {
        StereoBlobParams {
            blob: BlobParams::default(),
            tracker: TrackerParams::default(),
            stereo: StereoMatchParams::default(),
            use_predicted: true,
            max_predicted_frames: 3,
            reacquire_gate_m: 0.25,
            max_jump_m: 0.35,
            release_after_frames: 4,
            person: PersonPrior::default(),
            expected_gate_m: 0.2,
            disparity_search_px: 3,
        }
    }
}

impl StereoBlobParams {
    /// Checks the tracker and stereo settings, the re-acquisition and jump gates, the
    /// release count and the person prior.
    pub fn check(&self) -> Result<()> {
        self.tracker.check()?;
        self.stereo.check()?;
        if self.disparity_search_px > MAX_DISPARITY_SEARCH_PX {
            return Err(Error::InvalidParameter {
                name: "disparity_search_px",
                value: self.disparity_search_px as f64,
                reason: "must be at most MAX_DISPARITY_SEARCH_PX (64)",
            });
        }
        if !(self.reacquire_gate_m.is_finite() && self.reacquire_gate_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "reacquire_gate_m",
                value: self.reacquire_gate_m,
                reason: "must be finite and non-negative",
            });
        }
        if !(self.expected_gate_m.is_finite() && self.expected_gate_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "expected_gate_m",
                value: self.expected_gate_m,
                reason: "must be finite and non-negative",
            });
        }
        if !(self.max_jump_m.is_finite() && self.max_jump_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "max_jump_m",
                value: self.max_jump_m,
                reason: "must be finite and positive",
            });
        }
        if self.release_after_frames == 0 {
            return Err(Error::InvalidParameter {
                name: "release_after_frames",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        let p = &self.person;
        if !(p.max_reach_m.is_finite() && p.max_reach_m > 0.0) {
            return Err(Error::InvalidParameter {
                name: "person.max_reach_m",
                value: p.max_reach_m,
                reason: "must be finite and positive",
            });
        }
        if !(p.min_hand_to_head_area.is_finite() && p.min_hand_to_head_area >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "person.min_hand_to_head_area",
                value: p.min_hand_to_head_area,
                reason: "must be finite and non-negative",
            });
        }
        if !(p.min_shirt_fraction.is_finite() && (0.0..=1.0).contains(&p.min_shirt_fraction)) {
            return Err(Error::InvalidParameter {
                name: "person.min_shirt_fraction",
                value: p.min_shirt_fraction,
                reason: "must lie in [0, 1]",
            });
        }
        if !(p.max_hand_behind_head_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "person.max_hand_behind_head_m",
                value: p.max_hand_behind_head_m,
                reason: "must be non-negative (infinity allowed)",
            });
        }
        if !(p.max_hand_to_head_area >= p.min_hand_to_head_area) {
            return Err(Error::InvalidParameter {
                name: "person.max_hand_to_head_area",
                value: p.max_hand_to_head_area,
                reason: "must be at least min_hand_to_head_area",
            });
        }
        if let Some((lo, hi)) = p.head_height_m {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(Error::InvalidParameter {
                    name: "person.head_height_m",
                    value: lo,
                    reason: "must be a finite range (low <= high)",
                });
            }
        }
        Ok(())
    }
}

/// A stereo-matched pair of tracks of the current frame and its triangulated point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StereoPair {
    /// Id of the left camera's track.
    pub left_id: u64,
    /// Id of the right camera's track.
    pub right_id: u64,
    /// The left track's observation.
    pub left: BlobObservation,
    /// The right track's observation.
    pub right: BlobObservation,
    /// Triangulated world point (m).
    pub point: Point3<f64>,
    /// Whether either track is predicted or merged in this frame (its centroid comes
    /// from the motion model, so the disparity, and the depth, are unreliable).
    pub predicted: bool,
    /// The disparity of [`silhouette_disparity`] (px) when the point comes from it
    /// (see [`StereoBlobParams::disparity_search_px`]); `None`: triangulated from the
    /// centroids.
    pub silhouette_disparity: Option<f64>,
}

#[derive(Debug, Clone, Copy, Default)]
struct RoleSlot {
    /// `(left id, right id)` of the tracks that carry this part.
    ids: Option<(u64, u64)>,
    /// Last accepted triangulated position (m).
    last_point: Option<Point3<f64>>,
    /// Frames since the last accepted position.
    missing: usize,
}

/// The left image's foreground mask, for the shirt check of (re-)acquisition.
#[derive(Debug, Clone, Copy)]
struct ShirtMask<'a> {
    fg: &'a [u8],
    width: usize,
    height: usize,
}

impl ShirtMask<'_> {
    /// The fraction of foreground pixels in the window next to a blob: for the head,
    /// the box of the blob's width and 0.6 × its height right below its bounding box;
    /// for a hand, the ring between its bounding box and the box grown by half its
    /// larger side. 0 for a window outside the image.
    fn fraction_next_to(&self, o: &BlobObservation, head: bool) -> f64 {
        let (cx, cy, hw, hh) = (o.centroid.x, o.centroid.y, 0.5 * o.width, 0.5 * o.height);
        let (x0, x1, y0, y1, hole) = if head {
            (cx - hw, cx + hw, cy + hh, cy + hh + 1.2 * hh, None)
        } else {
            let g = hw.max(hh);
            (
                cx - hw - g,
                cx + hw + g,
                cy - hh - g,
                cy + hh + g,
                Some((cx - hw, cx + hw, cy - hh, cy + hh)),
            )
        };
        let clamp_x = |v: f64| v.round().clamp(0.0, self.width as f64 - 1.0) as usize;
        let clamp_y = |v: f64| v.round().clamp(0.0, self.height as f64 - 1.0) as usize;
        if self.width == 0 || self.height == 0 || x1 < 0.0 || y1 < 0.0 {
            return 0.0;
        }
        let (mut n, mut on) = (0usize, 0usize);
        for y in clamp_y(y0)..=clamp_y(y1) {
            let row = self
                .fg
                .get(y * self.width..(y + 1) * self.width)
                .unwrap_or(&[]);
            for x in clamp_x(x0)..=clamp_x(x1) {
                let inside = hole.is_some_and(|(a, b, c, d)| {
                    (a..=b).contains(&(x as f64)) && (c..=d).contains(&(y as f64))
                });
                if inside {
                    continue;
                }
                n += 1;
                on += usize::from(row.get(x).is_some_and(|&v| v != 0));
            }
        }
        if n == 0 {
            0.0
        } else {
            on as f64 / n as f64
        }
    }
}

/// Whether `point` fits the person prior for part `i` (0, 1: hands, 2: head): a hand
/// within reach of the head (when the head is known), the head within its height range.
fn in_person_prior(
    params: &StereoBlobParams,
    rig: &StereoRig,
    i: usize,
    point: &Point3<f64>,
    head: Option<Point3<f64>>,
) -> bool {
    let person = &params.person;
    if i == 2 {
        person
            .head_height_m
            .is_none_or(|(lo, hi)| (lo..=hi).contains(&point.z))
    } else {
        head.is_none_or(|h| person.hand_reach_ok(point, &h, Some(rig)))
    }
}

/// The position a pair gives a part: its triangulated point, or for a predicted or
/// merged pair (unreliable disparity) the point on the left camera's ray through its
/// left centroid at the range of `last`: the part's expected position
/// ([`StereoBlobTracker::set_expected`]) or else its last accepted one.
fn held_point(rig: &StereoRig, p: &StereoPair, last: Option<Point3<f64>>) -> Point3<f64> {
    match (p.predicted, last) {
        (true, Some(last)) => rig
            .left()
            .ray(p.left.centroid)
            .ok()
            .map_or(p.point, |(o, dir)| o + dir.into_inner() * (last - o).norm()),
        _ => p.point,
    }
}

/// Whether a pair that carries part `i`'s tracks may give its position this frame: it
/// fits the person prior and lies within the jump gate of the last accepted position
/// (`max_jump_m` per frame since then).
fn plausible(
    params: &StereoBlobParams,
    rig: &StereoRig,
    i: usize,
    slot: &RoleSlot,
    point: &Point3<f64>,
    head: Option<Point3<f64>>,
) -> bool {
    let jump_ok = slot
        .last_point
        .is_none_or(|last| (point - last).norm() <= params.max_jump_m * (1 + slot.missing) as f64);
    jump_ok && in_person_prior(params, rig, i, point, head)
}

/// The whole skin-blob stage of the paper for a calibrated stereo pair: per frame, the
/// 3-D positions `[c_1, c_2, c_3]` = `[left hand, right hand, head]` (m, world frame),
/// `None` for a part not found in both views (the paper's `c_i = 0`).
///
/// Per frame: blobs of each mask → one [`BlobTracker`] per camera → [`match_stereo`]
/// on the tracks' observations → [`triangulate`] each pair. Identity: at the first frame
/// with a triple of stereo pairs that fits the [`PersonPrior`],
/// [`assign_head_and_hands_with`]; afterwards a part keeps the pair with both of its
/// track ids, else a pair with one of them (the other view's track was re-created),
/// provided the pair passes the part's gates: within
/// [`StereoBlobParams::max_jump_m`] per frame of its last accepted position, a hand
/// within reach of the head, the head within its height range. A part without such a
/// pair gives `None`. When both of its tracks are gone, or after
/// [`StereoBlobParams::release_after_frames`] frames without a position, it is vacant
/// and re-acquired by the nearest unassigned pair that fits the person prior within
/// [`StereoBlobParams::reacquire_gate_m`] of its last position (widened by the jump gate
/// per frame missed); when all three are vacant the initialisation runs again.
#[derive(Debug, Clone)]
pub struct StereoBlobTracker {
    rig: StereoRig,
    params: StereoBlobParams,
    extract_left: BlobExtractor,
    extract_right: BlobExtractor,
    track_left: BlobTracker,
    track_right: BlobTracker,
    obs_left: Vec<BlobObservation>,
    obs_right: Vec<BlobObservation>,
    ids_left: Vec<u64>,
    ids_right: Vec<u64>,
    pred_left: Vec<bool>,
    pred_right: Vec<bool>,
    /// This frame's blob index of each usable measured track (`None`: predicted or
    /// merged).
    blob_left: Vec<Option<usize>>,
    blob_right: Vec<Option<usize>>,
    /// [`StereoRig::is_rectified`] of the rig.
    rectified: bool,
    pairs: Vec<StereoPair>,
    roles: [RoleSlot; 3],
    positions: [Option<Point3<f64>>; 3],
    /// Where each part is expected in the next frame ([`StereoBlobTracker::set_expected`]).
    expected: [Option<Point3<f64>>; 3],
}

impl StereoBlobTracker {
    /// A tracker for this rig; fails with [`Error::InvalidParameter`] for bad settings.
    pub fn new(rig: StereoRig, params: StereoBlobParams) -> Result<Self> {
        params.check()?;
        Ok(StereoBlobTracker {
            rectified: rig.is_rectified(),
            rig,
            params,
            extract_left: BlobExtractor::new(),
            extract_right: BlobExtractor::new(),
            track_left: BlobTracker::new(params.tracker)?,
            track_right: BlobTracker::new(params.tracker)?,
            obs_left: Vec::new(),
            obs_right: Vec::new(),
            ids_left: Vec::new(),
            ids_right: Vec::new(),
            pred_left: Vec::new(),
            pred_right: Vec::new(),
            blob_left: Vec::new(),
            blob_right: Vec::new(),
            pairs: Vec::new(),
            roles: [RoleSlot::default(); 3],
            positions: [None; 3],
            expected: [None; 3],
        })
    }

    /// Where the parts (`[left hand, right hand, head]`, m) are expected in the next
    /// frame, e.g. the particle filter's estimate `f_i(ŝ)` extrapolated by one frame;
    /// used by the next successful update only (one that returns an error keeps it). A part without a track is then re-acquired by the
    /// unassigned stereo pair nearest its expected position within
    /// [`StereoBlobParams::expected_gate_m`] that fits the person prior, before its last
    /// position is tried; when every part is lost and no triple of blobs fits the
    /// person prior, the parts are re-acquired one by one this way (a person whose
    /// other hand is hidden). A predicted or merged pair (whose disparity is
    /// unreliable) takes its range from the expected position instead of the part's
    /// last one (a merged head of a person walking towards the cameras). This closes
    /// the loop between the model and the blob stage; it is an extension of the paper,
    /// whose blob tracking runs on its own.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite coordinate (nothing is changed).
    pub fn set_expected(&mut self, expected: [Option<Point3<f64>>; 3]) -> Result<()> {
        for (i, p) in expected.iter().enumerate() {
            if let Some(v) = p.and_then(|p| p.iter().copied().find(|v| !v.is_finite())) {
                return Err(Error::NonFinite {
                    what: "expected part position",
                    index: i,
                    value: v,
                });
            }
        }
        self.expected = expected;
        Ok(())
    }

    /// One frame from the two skin masks (row-major, nonzero = skin) of the cameras'
    /// size `width × height`, without a foreground mask (no shirt check, see
    /// [`StereoBlobTracker::update_with_foreground`]).
    ///
    /// Errors: a size that is not the camera's ([`Error::ImageSizeMismatch`]) and those
    /// of [`BlobExtractor::extract`].
    pub fn update_masks(
        &mut self,
        left_mask: &[u8],
        right_mask: &[u8],
        width: usize,
        height: usize,
    ) -> Result<[Option<Point3<f64>>; 3]> {
        self.update_with_foreground(left_mask, right_mask, None, width, height)
    }

    /// As [`StereoBlobTracker::update_masks`], with the left image's foreground (shirt)
    /// mask (row-major, nonzero = foreground, same size): a blob is then taken for the
    /// head or a hand at (re-)acquisition only if shirt pixels are next to it — below
    /// the head (the neck and shoulders), around a hand (the sleeve) — which rejects
    /// skin-coloured objects of the room ([`PersonPrior::min_shirt_fraction`]).
    ///
    /// Errors: as [`StereoBlobTracker::update_masks`]; a foreground mask of another
    /// size ([`Error::ImageSizeMismatch`]).
    pub fn update_with_foreground(
        &mut self,
        left_mask: &[u8],
        right_mask: &[u8],
        left_foreground: Option<&[u8]>,
        width: usize,
        height: usize,
    ) -> Result<[Option<Point3<f64>>; 3]> {
        for (what, cam) in [
            ("left skin mask vs left camera", self.rig.left()),
            ("right skin mask vs right camera", self.rig.right()),
        ] {
            let expected = (cam.width() as usize, cam.height() as usize);
            if expected != (width, height) {
                return Err(Error::ImageSizeMismatch {
                    what,
                    expected,
                    got: (width, height),
                });
            }
        }
        if let Some(fg) = left_foreground {
            if fg.len() != width * height {
                return Err(Error::DimensionMismatch {
                    what: "left foreground mask (width × height pixels)",
                    expected: width * height,
                    got: fg.len(),
                });
            }
        }
        let bp = self.params.blob;
        // Extract both first (concurrently) so that a bad mask leaves the trackers
        // untouched.
        let (ex_l, ex_r) = (&mut self.extract_left, &mut self.extract_right);
        let (done_l, done_r) = rayon::join(
            || ex_l.extract(left_mask, width, height, &bp),
            || ex_r.extract(right_mask, width, height, &bp),
        );
        done_l?;
        done_r?;
        self.track_left.update(self.extract_left.blobs())?;
        self.track_right.update(self.extract_right.blobs())?;
        self.after_tracking(
            left_foreground.map(|fg| ShirtMask { fg, width, height }),
            true,
        )
    }

    /// One frame from already extracted blobs of each view.
    ///
    /// Errors: those of [`BlobTracker::update`].
    pub fn update_blobs(
        &mut self,
        left: &[Blob],
        right: &[Blob],
    ) -> Result<[Option<Point3<f64>>; 3]> {
        // Validate the right blobs before touching the left tracker.
        for (j, b) in right.iter().enumerate() {
            for v in [b.centroid.x, b.centroid.y] {
                if !v.is_finite() {
                    return Err(Error::NonFinite {
                        what: "right blob centroid",
                        index: j,
                        value: v,
                    });
                }
            }
        }
        self.track_left.update(left)?;
        self.track_right.update(right)?;
        self.after_tracking(None, false)
    }

    /// Stereo matching, triangulation and identity after both trackers have advanced;
    /// `labels`: the extractors hold this frame's label images (for
    /// [`silhouette_disparity`]).
    fn after_tracking(
        &mut self,
        shirt: Option<ShirtMask<'_>>,
        labels: bool,
    ) -> Result<[Option<Point3<f64>>; 3]> {
        let (use_predicted, max_predicted) =
            (self.params.use_predicted, self.params.max_predicted_frames);
        let usable = |t: &&Track| match t.state {
            TrackState::Measured => true,
            TrackState::Merged => use_predicted,
            TrackState::Predicted => use_predicted && t.missed <= max_predicted,
        };
        self.obs_left.clear();
        self.ids_left.clear();
        self.pred_left.clear();
        self.blob_left.clear();
        for t in self.track_left.tracks().iter().filter(usable) {
            self.obs_left.push(t.observation());
            self.ids_left.push(t.id);
            self.pred_left.push(t.is_predicted());
            self.blob_left
                .push(t.blob.filter(|_| t.state == TrackState::Measured));
        }
        self.obs_right.clear();
        self.ids_right.clear();
        self.pred_right.clear();
        self.blob_right.clear();
        for t in self.track_right.tracks().iter().filter(usable) {
            self.obs_right.push(t.observation());
            self.ids_right.push(t.id);
            self.pred_right.push(t.is_predicted());
            self.blob_right
                .push(t.blob.filter(|_| t.state == TrackState::Measured));
        }
        let matches = match_stereo(
            &self.obs_left,
            &self.obs_right,
            &self.rig,
            &self.params.stereo,
        )?;
        self.pairs.clear();
        for (a, b) in matches {
            let (l, r) = (self.obs_left[a], self.obs_right[b]);
            let predicted = self.pred_left.get(a).copied().unwrap_or(true)
                || self.pred_right.get(b).copied().unwrap_or(true);
            let refined = if labels && self.rectified && self.params.disparity_search_px > 0 {
                match (self.blob_left[a], self.blob_right[b]) {
                    (Some(i), Some(j)) => self.silhouette_point(i, j, &l, &r),
                    _ => None,
                }
            } else {
                None
            };
            // The gate of `stereo_cost` triangulated the centroids already.
            let found = match refined {
                Some((point, d)) => Some((point, Some(d))),
                None => triangulate(&self.rig, &l.centroid, &r.centroid)
                    .ok()
                    .map(|point| (point, None)),
            };
            if let Some((point, silhouette_disparity)) = found {
                self.pairs.push(StereoPair {
                    left_id: self.ids_left[a],
                    right_id: self.ids_right[b],
                    left: l,
                    right: r,
                    point,
                    predicted,
                    silhouette_disparity,
                });
            }
        }
        self.assign_roles(shirt);
        Ok(self.positions)
    }

    /// The point of a measured pair (left blob `i`, right blob `j` of this frame,
    /// observations `l`, `r`) at its silhouettes' disparity `d` on the rectified rig,
    /// with `(point, d)`: the image position is the mean of the left centroid and the
    /// right one shifted by `d`. `None` where [`silhouette_disparity`] finds no minimum
    /// or the point does not triangulate in front of the cameras (the label images
    /// and boxes are the extractors' own, so its errors cannot occur).
    fn silhouette_point(
        &self,
        i: usize,
        j: usize,
        l: &BlobObservation,
        r: &BlobObservation,
    ) -> Option<(Point3<f64>, f64)> {
        let (ex_l, ex_r) = (&self.extract_left, &self.extract_right);
        // A track measured from a merged blob it dominates matches the whole blob: the
        // partners' pixels (at most `merge_dominance` of its area, a still patch of the
        // background, say) add to nearly every shift's cost alike, where its centroid
        // "minus the partners" rests on their predicted positions. On the demo's
        // calibration scenes leaving such pairs to the centroids put a pointing hand
        // 11 cm off in depth for a whole hold.
        let (bl, br) = (ex_l.blobs().get(i)?, ex_r.blobs().get(j)?);
        let (width, height) = ex_l.size();
        // Labels are `k + 1` for blob `k` ([`BlobExtractor::labels`]).
        let d = silhouette_disparity(
            ex_l.labels(),
            i as u32 + 1,
            bl.bbox,
            ex_r.labels(),
            j as u32 + 1,
            br.bbox,
            width,
            height,
            l.centroid.x - r.centroid.x,
            self.params.disparity_search_px,
        )
        .ok()
        .flatten()
        .filter(|&d| d > 0.0)?;
        let x = 0.5 * (l.centroid.x + r.centroid.x + d);
        let y = 0.5 * (l.centroid.y + r.centroid.y);
        let point = triangulate(&self.rig, &Point2::new(x, y), &Point2::new(x - d, y)).ok()?;
        let range = (point - self.rig.left().centre()).norm();
        let (near, far) = self.params.stereo.depth_range_m;
        (range >= near && range <= far).then_some((point, d))
    }

    fn assign_roles(&mut self, shirt: Option<ShirtMask<'_>>) {
        let expected = std::mem::take(&mut self.expected);
        let pairs = &self.pairs;
        let min_shirt = self.params.person.min_shirt_fraction;
        let shirt_ok = |i: usize, o: &BlobObservation| {
            shirt.is_none_or(|m| m.fraction_next_to(o, i == 2) >= min_shirt)
        };
        let params = &self.params;
        let mut taken = vec![false; pairs.len()];
        let mut found: [Option<usize>; 3] = [None; 3];
        // The head first: the hands' reach gate needs its position.
        const ORDER: [usize; 3] = [2, 0, 1];
        for &i in &ORDER {
            let slot = &self.roles[i];
            let Some((l_id, r_id)) = slot.ids else {
                continue;
            };
            let head_last = self.roles[2].last_point;
            let head = found[2]
                .map(|k| held_point(&self.rig, &pairs[k], expected[2].or(head_last)))
                .or(head_last);
            // Both ids, then either id; the pair must pass the part's gates (with the
            // position it would give, see `held_point`).
            for exact in [true, false] {
                if found[i].is_some() {
                    break;
                }
                found[i] = pairs.iter().enumerate().position(|(k, p)| {
                    !taken[k]
                        && if exact {
                            p.left_id == l_id && p.right_id == r_id
                        } else {
                            p.left_id == l_id || p.right_id == r_id
                        }
                        && plausible(
                            params,
                            &self.rig,
                            i,
                            slot,
                            &held_point(&self.rig, p, expected[i].or(slot.last_point)),
                            head,
                        )
                });
            }
            if let Some(k) = found[i] {
                taken[k] = true;
            }
        }
        // Parts whose tracks are both gone, or that failed their gates too long, become
        // vacant.
        for (slot, f) in self.roles.iter_mut().zip(&found) {
            if let (Some((l_id, r_id)), None) = (slot.ids, f) {
                let gone =
                    self.track_left.track(l_id).is_none() && self.track_right.track(r_id).is_none();
                if gone || slot.missing + 1 >= params.release_after_frames {
                    slot.ids = None;
                }
            }
        }
        let mut by_expectation = false;
        if self.roles.iter().all(|s| s.ids.is_none()) {
            // (Re-)initialisation on the unassigned pairs.
            let free: Vec<usize> = (0..pairs.len()).filter(|&k| !taken[k]).collect();
            let cands: Vec<BlobObservation> = free.iter().map(|&k| pairs[k].left).collect();
            let points: Vec<Point3<f64>> = free.iter().map(|&k| pairs[k].point).collect();
            let allowed = |c: usize, head: bool| {
                cands
                    .get(c)
                    .is_some_and(|o| shirt_ok(if head { 2 } else { 0 }, o))
            };
            if let Some(parts) =
                assign_filtered(&cands, &points, Some(&self.rig), &params.person, allowed)
            {
                for (f, &c) in found.iter_mut().zip(&parts) {
                    *f = Some(free[c]);
                    taken[free[c]] = true;
                }
            } else {
                // No triple: the parts one by one at their expected positions, if any.
                by_expectation = expected.iter().any(Option::is_some);
            }
        }
        if by_expectation || self.roles.iter().any(|s| s.ids.is_some()) {
            // Vacant parts: the nearest unassigned pair to the expected position within
            // its gate, or else to the last position within the re-acquisition gate
            // (widened by the jump gate per frame missed), that fits the person prior.
            // Only expected positions when every part was lost.
            let head_blob = found[2].map(|k| (pairs[k].left.area, pairs[k].point));
            let centre = self.rig.left().centre();
            for &i in &ORDER {
                let slot = &self.roles[i];
                if slot.ids.is_some() || found[i].is_some() {
                    continue;
                }
                let widened = (params.reacquire_gate_m + params.max_jump_m * slot.missing as f64)
                    .min(params.person.max_reach_m);
                let last = slot.last_point.filter(|_| !by_expectation);
                let head = found[2]
                    .map(|k| pairs[k].point)
                    .or(self.roles[2].last_point.filter(|_| !by_expectation))
                    .or(expected[2]);
                // The expected position with its gate first, then the last position.
                let references = [
                    expected[i].map(|e| (e, params.expected_gate_m)),
                    last.map(|l| (l, widened)),
                ];
                for (reference, gate) in references.into_iter().flatten() {
                    let mut best: Option<(f64, usize)> = None;
                    for (k, p) in pairs.iter().enumerate() {
                        let d = (p.point - reference).norm();
                        let big_enough = i == 2
                            || head_blob.is_none_or(|(a, hp)| {
                                params.person.hand_size_ok(
                                    p.left.area,
                                    &p.point,
                                    a,
                                    &hp,
                                    Some(&centre),
                                )
                            });
                        if !taken[k]
                            && d <= gate
                            && big_enough
                            && shirt_ok(i, &p.left)
                            && in_person_prior(params, &self.rig, i, &p.point, head)
                            && best.is_none_or(|(bd, _)| d < bd)
                        {
                            best = Some((d, k));
                        }
                    }
                    if let Some((_, k)) = best {
                        found[i] = Some(k);
                        taken[k] = true;
                        break;
                    }
                }
            }
        }
        for (((slot, pos), f), e) in self
            .roles
            .iter_mut()
            .zip(self.positions.iter_mut())
            .zip(&found)
            .zip(&expected)
        {
            *pos = match f {
                Some(k) => {
                    let p = &pairs[*k];
                    // A predicted or merged pair keeps the depth of the part's expected
                    // or else last position along the left camera's ray through its
                    // centroid.
                    let point = held_point(&self.rig, p, e.or(slot.last_point));
                    slot.ids = Some((p.left_id, p.right_id));
                    slot.last_point = Some(point);
                    slot.missing = 0;
                    Some(point)
                }
                None => {
                    slot.missing += 1;
                    None
                }
            };
        }
    }

    /// The positions `[c_1, c_2, c_3]` (m) of the last frame.
    pub fn positions(&self) -> [Option<Point3<f64>>; 3] {
        self.positions
    }

    /// The position of one part in the last frame.
    pub fn position(&self, part: BodyPart) -> Option<Point3<f64>> {
        self.positions[part.index()]
    }

    /// `(left id, right id)` of the tracks that carry each part, `None` when vacant.
    pub fn part_track_ids(&self) -> [Option<(u64, u64)>; 3] {
        [self.roles[0].ids, self.roles[1].ids, self.roles[2].ids]
    }

    /// The stereo pairs of the last frame.
    pub fn pairs(&self) -> &[StereoPair] {
        &self.pairs
    }

    /// The left camera's tracker.
    pub fn left_tracker(&self) -> &BlobTracker {
        &self.track_left
    }

    /// The right camera's tracker.
    pub fn right_tracker(&self) -> &BlobTracker {
        &self.track_right
    }

    /// The left camera's extractor (blobs and label image of the last mask).
    pub fn left_extractor(&self) -> &BlobExtractor {
        &self.extract_left
    }

    /// The right camera's extractor.
    pub fn right_extractor(&self) -> &BlobExtractor {
        &self.extract_right
    }

    /// The rig.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The settings.
    pub fn params(&self) -> &StereoBlobParams {
        &self.params
    }

    /// Forgets all tracks and identities.
    pub fn reset(&mut self) {
        self.track_left.reset();
        self.track_right.reset();
        self.pairs.clear();
        self.roles = [RoleSlot::default(); 3];
        self.positions = [None; 3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(cost: &[f64], rows: usize, cols: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        assign_one_to_one(cost, rows, cols, &mut out);
        out
    }

    #[test]
    fn assignment_prefers_more_pairs_then_lower_cost() {
        const X: f64 = f64::INFINITY;
        // Row 0 alone would take column 0 (cost 1); both rows fit only as 0-1, 1-0.
        let cost = [1.0, 5.0, 2.0, X];
        assert_eq!(brute(&cost, 2, 2), vec![(0, 1), (1, 0)]);
        // Same count: least total cost (0-1 + 1-0 = 2 < 0-0 + 1-1 = 4).
        let cost = [2.0, 1.0, 1.0, 2.0];
        assert_eq!(brute(&cost, 2, 2), vec![(0, 1), (1, 0)]);
        // Nothing admissible.
        assert!(brute(&[X, X], 1, 2).is_empty());
    }

    #[test]
    fn greedy_beyond_the_brute_force_limit() {
        let n = BRUTE_FORCE_MAX + 1;
        let mut cost = vec![f64::INFINITY; n * n];
        for i in 0..n {
            cost[i * n + (n - 1 - i)] = i as f64;
        }
        let got = brute(&cost, n, n);
        assert_eq!(got, (0..n).map(|i| (i, n - 1 - i)).collect::<Vec<_>>());
    }
}
