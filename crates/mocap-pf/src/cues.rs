//! The likelihood functions of paper 04 (Azad et al. 2007, §II-A–C, §III-B–D), in log
//! form (`ln p` up to a constant), so that a particle filter can normalise weights
//! without underflow.
//!
//! - **Edge cue** `p_g` (§II-A): the spread, `[0, 1]`-remapped gradient map read at the
//!   `M_g` projected edge points of a configuration, `g_m`;
//!   SSD form `ln p_g = −Σ (1 − g_m)² / (2 σ_g² M_g)` and the paper's cheaper SAD form
//!   (§III-D) `ln p'_g = −(1 − Σ g_m / M_g) / (2 σ_g²)` ([`EdgeForm`]).
//! - **Region cue** `p_r` (eq. 1): the foreground map read at the `M_r` pixels of the
//!   projected body regions, `ln p_r = −Σ (1 − r_m)² / (2 σ_r² M_r)`.
//! - **Distance cue** `p_d` (§III-B, §III-D): `ln p'_d = −Σ_i d_i(s, c_i) / (2 σ_d²)`
//!   with `d_i = |f_i(s) − c_i|²` for an observed entity and `d_i = 0` for a missing
//!   one (`c_i = 0` in the paper).
//! - **Fusion** (§II-C, §III-D): the product of the likelihoods, i.e. the sum of their
//!   logarithms; implicit stereo multiplies the image cues of both views.
//!
//! Maps are read at the nearest pixel; points outside the image read 0 (no edge, no
//! foreground).

use crate::error::{Error, Result};
use nalgebra::{Point2, Point3};
use serde::{Deserialize, Serialize};

/// A read-only single-channel `f32` map (gradient map or foreground map, values in
/// `[0, 1]`), row-major.
#[derive(Debug, Clone, Copy)]
pub struct MapRef<'a> {
    data: &'a [f32],
    width: usize,
    height: usize,
}

impl<'a> MapRef<'a> {
    /// A map of `width × height` values.
    ///
    /// # Errors
    /// [`Error::Degenerate`] for a zero size, [`Error::DimensionMismatch`] if `data` does
    /// not hold `width · height` values.
    pub fn new(data: &'a [f32], width: usize, height: usize) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::Degenerate {
                what: "cue map",
                reason: "zero width or height",
            });
        }
        let expected = width.checked_mul(height).ok_or(Error::InvalidParameter {
            name: "cue map size",
            value: width as f64 * height as f64,
            reason: "width · height overflows",
        })?;
        if width > i32::MAX as usize || height > i32::MAX as usize {
            return Err(Error::InvalidParameter {
                name: "cue map size",
                value: width.max(height) as f64,
                reason: "width and height must be below 2^31",
            });
        }
        if data.len() != expected {
            return Err(Error::DimensionMismatch {
                what: "cue map data",
                expected,
                got: data.len(),
            });
        }
        Ok(Self {
            data,
            width,
            height,
        })
    }

    /// `(width, height)`.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    /// The value at the pixel nearest `p` (pixel centres at integer coordinates), 0
    /// outside the image or for a non-finite point.
    #[inline]
    pub fn at(&self, p: &Point2<f64>) -> f32 {
        // Round half up; `as` saturates, and NaN becomes 0 — so test the range first.
        // In range, the conversion through `i32` is exact ([`MapRef::new`] bounds the
        // size) and cheaper than a direct `as usize` (no unsigned fix-up).
        let (x, y) = (p.x + 0.5, p.y + 0.5);
        if !(x >= 0.0 && y >= 0.0 && x < self.width as f64 && y < self.height as f64) {
            return 0.0;
        }
        self.data
            .get((y as i32 as usize) * self.width + x as i32 as usize)
            .copied()
            .unwrap_or(0.0)
    }
}

/// Which form of the edge cue (§II-A, §III-D).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub enum EdgeForm {
    /// Sum of squared differences `Σ (1 − g_m)² / M_g` (§II-A).
    Ssd,
    /// Sum of absolute differences `1 − Σ g_m / M_g` (§III-D; the paper's choice).
    #[default]
    Sad,
}

/// The edge cue's error of one view: `Σ (1 − g_m)² / M_g` ([`EdgeForm::Ssd`]) or
/// `1 − Σ g_m / M_g` ([`EdgeForm::Sad`]), in `[0, 1]`; 1 without points (nothing of
/// the model is seen: the worst value, so a configuration out of view is not
/// favoured).
pub fn edge_error(map: &MapRef<'_>, points: &[Point2<f64>], form: EdgeForm) -> f64 {
    if points.is_empty() {
        return 1.0;
    }
    let m = points.len() as f64;
    match form {
        EdgeForm::Ssd => {
            points
                .iter()
                .map(|p| {
                    let d = 1.0 - f64::from(map.at(p));
                    d * d
                })
                .sum::<f64>()
                / m
        }
        EdgeForm::Sad => 1.0 - points.iter().map(|p| f64::from(map.at(p))).sum::<f64>() / m,
    }
}

/// The region cue's error of one view, `Σ (1 − r_m)² / M_r` (eq. 1), in `[0, 1]`; 1
/// without points.
pub fn region_error(map: &MapRef<'_>, points: &[Point2<f64>]) -> f64 {
    edge_error(map, points, EdgeForm::Ssd)
}

/// `Σ_i d_i(s, c_i)` (§III-D): squared distances (m²) of the model's entities `f_i(s)`
/// from the observed ones, 0 for an entity not observed.
pub fn distance_sum(model: &[Point3<f64>; 3], observed: &[Option<Point3<f64>>; 3]) -> f64 {
    model
        .iter()
        .zip(observed)
        .map(|(f, c)| c.map_or(0.0, |c| (f - c).norm_squared()))
        .sum()
}

/// As [`distance_sum`] with each difference split along and across the viewing ray from
/// `origin` (the stereo head) through the observed `c_i`: `|Δ_⊥|² + (w · Δ_∥)²`.
/// `w = 1` is the paper's `d_i`; `w < 1` trusts the triangulated depth less than the
/// image position, as stereo triangulation deserves: at a range `r` with baseline `b`
/// the depth is `r / b` times less certain than the lateral position (about 20× at
/// 2.4 m with 11 cm).
pub fn distance_sum_along_rays(
    model: &[Point3<f64>; 3],
    observed: &[Option<Point3<f64>>; 3],
    origin: &Point3<f64>,
    depth_weight: f64,
) -> f64 {
    let w2 = depth_weight * depth_weight;
    model
        .iter()
        .zip(observed)
        .map(|(f, c)| {
            c.map_or(0.0, |c| {
                let d = f - c;
                let total = d.norm_squared();
                match (c - origin).try_normalize(1e-9) {
                    Some(ray) => {
                        let along = d.dot(&ray);
                        total - along * along + w2 * along * along
                    }
                    None => total,
                }
            })
        })
        .sum()
}

/// The widths of the cues (§II-A–C, §III-D).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CueParams {
    /// `σ_g` of the edge cue (dimensionless: the error is in `[0, 1]`).
    pub sigma_g: f64,
    /// `σ_r` of the region cue (dimensionless).
    pub sigma_r: f64,
    /// `σ_d` of the distance cue (m).
    pub sigma_d: f64,
    /// The edge cue's form.
    pub edge_form: EdgeForm,
    /// Weight of the distance along the viewing ray in `d_i`
    /// ([`distance_sum_along_rays`]); 1 is the paper's isotropic `d_i`.
    pub depth_weight: f64,
}

impl CueParams {
    /// Checks that every width is finite and positive.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad width.
    pub fn check(&self) -> Result<()> {
        for (name, v) in [
            ("sigma_g", self.sigma_g),
            ("sigma_r", self.sigma_r),
            ("sigma_d", self.sigma_d),
            ("depth_weight", self.depth_weight),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        Ok(())
    }

    /// `ln p_g` from an edge error (per view; sum the views for implicit stereo).
    #[inline]
    pub fn ln_edge(&self, error: f64) -> f64 {
        -error / (2.0 * self.sigma_g * self.sigma_g)
    }

    /// `ln p_r` from a region error.
    #[inline]
    pub fn ln_region(&self, error: f64) -> f64 {
        -error / (2.0 * self.sigma_r * self.sigma_r)
    }

    /// `ln p_d` from `Σ d_i` (m²).
    #[inline]
    pub fn ln_distance(&self, distance_sum_m2: f64) -> f64 {
        -distance_sum_m2 / (2.0 * self.sigma_d * self.sigma_d)
    }
}
