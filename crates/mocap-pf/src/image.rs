//! The per-image processing pipeline of §IV and Fig. 3 (Azad et al. 2007), applied to
//! each image of the stereo pair:
//!
//! 1. [`gaussian_3x3`] — 3×3 Gaussian smoothing of the RGB input;
//! 2. [`rgb_to_hsv`] — RGB → HSV in OpenCV's 8-bit convention;
//! 3. [`segment`] — fixed-interval colour segmentation, once for skin ([`HsvInterval::skin`])
//!    and once for the foreground (the shirt colour, [`HsvInterval::shirt`]);
//!    [`segment_skin_and_foreground`] does both in one pass;
//! 4. [`binary_gradient`] — the "simple combination of a 2×1 and a 1×2 gradient operator"
//!    on the binarised foreground;
//! 5. [`gradient_map`] / [`GradientMapFilter`] — the gradient image blurred by a separable
//!    Gaussian and remapped to `[0, 1]` (the spread gradient map of Deutscher et al. 2000
//!    that the edge cue `p_g` samples along projected model edges).
//!
//! [`Pipeline`] runs all stages with buffers it owns and reuses: after the first frame (and
//! as long as the image size does not change) a call to [`Pipeline::process`] allocates
//! nothing. It records the time of each stage ([`StageTimings`], Table I of the paper).
//!
//! # Image conventions
//! Images are row-major, top row first, with interleaved channels; pixel `(x, y)` is column
//! `x`, row `y`, and `(0, 0)` is the top-left pixel (its centre is the origin of the camera's
//! pixel coordinates, see the workspace conventions). Every image type has a validated
//! constructor ([`RgbImage::new`], [`RgbImage::zeros`], [`RgbImage::from_fn`]) that rejects a
//! zero width or height ([`Error::Empty`]) and a data length that does not match
//! ([`Error::DimensionMismatch`]). The `Default` of each type is the empty 0×0 image: a
//! placeholder for an output buffer; every operation rejects it as an input.
//!
//! Output buffers are passed as `&mut` and resized to the input's size with `resize_to`,
//! which keeps the allocation when the size does not grow.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------
// Image types
// ---------------------------------------------------------------------------------------

/// Reads and writes one pixel from/to its samples (private helper of the image types).
trait Pixel<T>: Copy {
    fn read(samples: &[T]) -> Option<Self>;
    fn write(self, samples: &mut [T]);
}

impl Pixel<u8> for u8 {
    fn read(samples: &[u8]) -> Option<Self> {
        samples.first().copied()
    }
    fn write(self, samples: &mut [u8]) {
        if let Some(s) = samples.first_mut() {
            *s = self;
        }
    }
}

impl Pixel<f32> for f32 {
    fn read(samples: &[f32]) -> Option<Self> {
        samples.first().copied()
    }
    fn write(self, samples: &mut [f32]) {
        if let Some(s) = samples.first_mut() {
            *s = self;
        }
    }
}

impl Pixel<u8> for [u8; 3] {
    fn read(samples: &[u8]) -> Option<Self> {
        samples.first_chunk::<3>().copied()
    }
    fn write(self, samples: &mut [u8]) {
        if let Some(s) = samples.first_chunk_mut::<3>() {
            *s = self;
        }
    }
}

/// Number of samples of a `width` × `height` image with `channels` samples per pixel.
fn sample_count(width: usize, height: usize, channels: usize, what: &'static str) -> Result<usize> {
    if width == 0 || height == 0 {
        return Err(Error::Empty { what });
    }
    width
        .checked_mul(height)
        .and_then(|n| n.checked_mul(channels))
        .ok_or(Error::InvalidParameter {
            name: "width * height",
            value: width as f64 * height as f64,
            reason: "the image is too large to address",
        })
}

macro_rules! image_type {
    (
        $(#[$meta:meta])*
        $name:ident, sample = $t:ty, channels = $ch:literal, pixel = $px:ty, label = $label:literal
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Default, PartialEq)]
        pub struct $name {
            width: usize,
            height: usize,
            data: Vec<$t>,
        }

        impl $name {
            /// Samples per pixel (interleaved).
            pub const CHANNELS: usize = $ch;

            #[doc = concat!(
                "A ", $label, " of `width` × `height` pixels from its row-major, interleaved ",
                "samples (`width * height * ", stringify!($ch), "` of them).\n\n",
                "# Errors\n[`Error::Empty`] for a zero width or height, ",
                "[`Error::DimensionMismatch`] if `data` has the wrong length, and the ",
                "type's sample check (see the type's documentation)."
            )]
            pub fn new(width: usize, height: usize, data: Vec<$t>) -> Result<Self> {
                let len = sample_count(width, height, $ch, $label)?;
                if data.len() != len {
                    return Err(Error::DimensionMismatch {
                        what: concat!($label, " data length"),
                        expected: len,
                        got: data.len(),
                    });
                }
                Self::check_samples(&data)?;
                Ok(Self { width, height, data })
            }

            #[doc = concat!(
                "A ", $label, " of `width` × `height` pixels with every sample zero.\n\n",
                "# Errors\n[`Error::Empty`] for a zero width or height."
            )]
            pub fn zeros(width: usize, height: usize) -> Result<Self> {
                let len = sample_count(width, height, $ch, $label)?;
                Ok(Self { width, height, data: vec![<$t>::default(); len] })
            }

            #[doc = concat!(
                "A ", $label, " of `width` × `height` pixels whose pixel `(x, y)` is `f(x, y)`.\n\n",
                "# Errors\nAs [`Self::new`]."
            )]
            pub fn from_fn(
                width: usize,
                height: usize,
                mut f: impl FnMut(usize, usize) -> $px,
            ) -> Result<Self> {
                let mut image = Self::zeros(width, height)?;
                for (i, samples) in image.data.chunks_exact_mut($ch).enumerate() {
                    let p = f(i % width, i / width);
                    Self::check_pixel(p)?;
                    p.write(samples);
                }
                Ok(image)
            }

            /// Width in pixels (0 only for the empty default image).
            pub fn width(&self) -> usize {
                self.width
            }

            /// Height in pixels (0 only for the empty default image).
            pub fn height(&self) -> usize {
                self.height
            }

            /// `(width, height)` in pixels.
            pub fn dimensions(&self) -> (usize, usize) {
                (self.width, self.height)
            }

            /// Whether the image has no pixels (only the `Default` placeholder).
            pub fn is_empty(&self) -> bool {
                self.data.is_empty()
            }

            /// All samples, row-major and interleaved.
            pub fn as_slice(&self) -> &[$t] {
                &self.data
            }

            /// The samples, consuming the image.
            pub fn into_vec(self) -> Vec<$t> {
                self.data
            }

            /// The samples of row `y` (`width * CHANNELS` of them), `None` outside the image.
            pub fn row(&self, y: usize) -> Option<&[$t]> {
                if y >= self.height {
                    return None;
                }
                let stride = self.width * $ch;
                self.data.get(y * stride..(y + 1) * stride)
            }

            /// Pixel `(x, y)` (column, row), `None` outside the image.
            pub fn get(&self, x: usize, y: usize) -> Option<$px> {
                let i = self.index(x, y)?;
                <$px as Pixel<$t>>::read(self.data.get(i..)?)
            }

            /// Pixel `(x, y)` (column, row).
            ///
            /// # Errors
            /// [`Error::InvalidParameter`] naming the coordinate (`"x"` or `"y"`) that lies
            /// outside the image.
            pub fn pixel(&self, x: usize, y: usize) -> Result<$px> {
                self.get(x, y).ok_or_else(|| self.out_of_bounds(x, y))
            }

            /// Sets pixel `(x, y)` (column, row) to `value`.
            ///
            /// # Errors
            /// [`Error::InvalidParameter`] for a coordinate outside the image, and the type's
            /// sample check.
            pub fn set(&mut self, x: usize, y: usize, value: $px) -> Result<()> {
                Self::check_pixel(value)?;
                let i = self.index(x, y).ok_or_else(|| self.out_of_bounds(x, y))?;
                if let Some(samples) = self.data.get_mut(i..) {
                    value.write(samples);
                }
                Ok(())
            }

            /// Makes this a `width` × `height` image for reuse as an output buffer. Keeps the
            /// allocation unless the image grows beyond its capacity; does nothing if the
            /// size is unchanged. After a size change the pixel values are unspecified (every
            /// operation of this module overwrites all of them).
            ///
            /// # Errors
            /// [`Error::Empty`] for a zero width or height.
            pub fn resize_to(&mut self, width: usize, height: usize) -> Result<()> {
                if (width, height) == (self.width, self.height) && !self.data.is_empty() {
                    return Ok(());
                }
                let len = sample_count(width, height, $ch, $label)?;
                self.data.resize(len, <$t>::default());
                self.width = width;
                self.height = height;
                Ok(())
            }

            /// Index of the first sample of pixel `(x, y)`.
            fn index(&self, x: usize, y: usize) -> Option<usize> {
                (x < self.width && y < self.height).then(|| (y * self.width + x) * $ch)
            }

            fn out_of_bounds(&self, x: usize, y: usize) -> Error {
                if x >= self.width {
                    Error::InvalidParameter {
                        name: "x",
                        value: x as f64,
                        reason: "pixel column outside the image",
                    }
                } else {
                    Error::InvalidParameter {
                        name: "y",
                        value: y as f64,
                        reason: "pixel row outside the image",
                    }
                }
            }

            /// Mutable samples for the operations of this module (which keep the type's
            /// sample invariant).
            #[allow(dead_code)]
            fn samples_mut(&mut self) -> &mut [$t] {
                &mut self.data
            }

            /// `Err(Error::Empty)` for the empty placeholder image.
            #[allow(dead_code)]
            fn check_input(&self, what: &'static str) -> Result<(usize, usize)> {
                if self.data.is_empty() {
                    Err(Error::Empty { what })
                } else {
                    Ok((self.width, self.height))
                }
            }
        }
    };
}

image_type! {
    /// An 8-bit RGB image: interleaved `R, G, B` samples, row-major, top row first.
    RgbImage, sample = u8, channels = 3, pixel = [u8; 3], label = "RgbImage"
}

image_type! {
    /// An 8-bit single-channel image: a segmentation mask (0 / 255) or a gradient image.
    GrayImage, sample = u8, channels = 1, pixel = u8, label = "GrayImage"
}

image_type! {
    /// An 8-bit HSV image in OpenCV's convention: interleaved `H, S, V` samples with
    /// `H ∈ 0..=179` (degrees / 2) and `S, V ∈ 0..=255`; see [`rgb_to_hsv`] for the
    /// formulas. Constructors and [`HsvImage::set`] reject a hue above 179
    /// ([`Error::InvalidParameter`]).
    HsvImage, sample = u8, channels = 3, pixel = [u8; 3], label = "HsvImage"
}

image_type! {
    /// A single-channel `f32` image, e.g. the gradient map in `[0, 1]`. Constructors and
    /// [`FloatImage::set`] reject NaN and infinite values ([`Error::NonFinite`]).
    FloatImage, sample = f32, channels = 1, pixel = f32, label = "FloatImage"
}

impl RgbImage {
    fn check_samples(_: &[u8]) -> Result<()> {
        Ok(())
    }
    fn check_pixel(_: [u8; 3]) -> Result<()> {
        Ok(())
    }

    /// All samples, mutable (row-major, interleaved `R, G, B`).
    pub fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// The samples of row `y` (`3 * width` of them), mutable; `None` outside the image.
    pub fn row_mut(&mut self, y: usize) -> Option<&mut [u8]> {
        let stride = 3 * self.width;
        if y >= self.height {
            return None;
        }
        self.data.get_mut(y * stride..(y + 1) * stride)
    }
}

impl GrayImage {
    fn check_samples(_: &[u8]) -> Result<()> {
        Ok(())
    }
    fn check_pixel(_: u8) -> Result<()> {
        Ok(())
    }

    /// All samples, mutable (row-major).
    pub fn as_mut_slice(&mut self) -> &mut [u8] {
        &mut self.data
    }

    /// The samples of row `y` (`width` of them), mutable; `None` outside the image.
    pub fn row_mut(&mut self, y: usize) -> Option<&mut [u8]> {
        let stride = self.width;
        if y >= self.height {
            return None;
        }
        self.data.get_mut(y * stride..(y + 1) * stride)
    }

    /// Number of non-zero pixels (the area of a mask).
    pub fn count_nonzero(&self) -> usize {
        self.data.iter().filter(|&&v| v != 0).count()
    }
}

impl HsvImage {
    fn check_samples(data: &[u8]) -> Result<()> {
        let (pixels, _) = data.as_chunks::<3>();
        pixels.iter().try_for_each(|&p| Self::check_pixel(p))
    }
    fn check_pixel(p: [u8; 3]) -> Result<()> {
        if p[0] > HUE_MAX {
            return Err(Error::InvalidParameter {
                name: "hue",
                value: f64::from(p[0]),
                reason: "8-bit hue must be in 0..=179 (degrees / 2)",
            });
        }
        Ok(())
    }
}

impl FloatImage {
    fn check_samples(data: &[f32]) -> Result<()> {
        match data.iter().position(|v| !v.is_finite()) {
            Some(index) => Err(Error::NonFinite {
                what: "FloatImage data",
                index,
                value: f64::from(data[index]),
            }),
            None => Ok(()),
        }
    }
    fn check_pixel(p: f32) -> Result<()> {
        if p.is_finite() {
            Ok(())
        } else {
            Err(Error::NonFinite {
                what: "FloatImage pixel",
                index: 0,
                value: f64::from(p),
            })
        }
    }
}

// ---------------------------------------------------------------------------------------
// 1. 3×3 Gaussian smoothing
// ---------------------------------------------------------------------------------------

/// 3×3 Gaussian smoothing of an RGB image, each channel separately: kernel
/// `[1 2 1]ᵀ [1 2 1] / 16`, borders replicated (a pixel outside the image takes the value of
/// the nearest pixel inside), exact integer arithmetic with round-half-up:
/// `dst = (Σ wᵢ·srcᵢ + 8) >> 4`. `dst` is resized to `src`'s size.
///
/// # Errors
/// [`Error::Empty`] if `src` is the empty placeholder image.
pub fn gaussian_3x3(src: &RgbImage, dst: &mut RgbImage) -> Result<()> {
    let (w, h) = src.check_input("gaussian_3x3 input")?;
    dst.resize_to(w, h)?;
    let stride = 3 * w;
    let s = src.as_slice();
    for (y, out) in dst.samples_mut().chunks_exact_mut(stride).enumerate() {
        let row = |r: usize| &s[r * stride..(r + 1) * stride];
        let up = row(y.saturating_sub(1));
        let mid = row(y);
        let down = row((y + 1).min(h - 1));
        gaussian_row(up, mid, down, out);
    }
    Ok(())
}

/// One output row of [`gaussian_3x3`] from the three (replicated) source rows; all four
/// slices have length `3 * width`.
fn gaussian_row(up: &[u8], mid: &[u8], down: &[u8], out: &mut [u8]) {
    let n = out.len();
    let vsum = |i: usize| u16::from(up[i]) + 2 * u16::from(mid[i]) + u16::from(down[i]);
    // Interior pixels x = 1..w-1: samples 3..n-3. Equal-length slices let the compiler drop
    // the bounds checks and vectorise the loop (u16 lanes; the sum is at most 16 * 255).
    if n > 6 {
        let m = n - 6;
        let o = &mut out[3..3 + m];
        let (ul, uc, ur) = (&up[..m], &up[3..3 + m], &up[6..6 + m]);
        let (ml, mc, mr) = (&mid[..m], &mid[3..3 + m], &mid[6..6 + m]);
        let (dl, dc, dr) = (&down[..m], &down[3..3 + m], &down[6..6 + m]);
        #[allow(clippy::needless_range_loop)] // nine equal-length slices: index form is clearest
        for i in 0..m {
            let l = u16::from(ul[i]) + 2 * u16::from(ml[i]) + u16::from(dl[i]);
            let c = u16::from(uc[i]) + 2 * u16::from(mc[i]) + u16::from(dc[i]);
            let r = u16::from(ur[i]) + 2 * u16::from(mr[i]) + u16::from(dr[i]);
            o[i] = ((l + 2 * c + r + 8) >> 4) as u8;
        }
    }
    // Border pixels x = 0 and x = w-1 with the outside neighbour replicated (for w = 1 both
    // neighbours are the pixel itself).
    let last = n - 3;
    for c in 0..3 {
        let first = vsum(c);
        let right = if n > 3 { vsum(c + 3) } else { first };
        out[c] = ((3 * first + right + 8) >> 4) as u8;
        let end = vsum(last + c);
        let left = if n > 3 { vsum(last - 3 + c) } else { end };
        out[last + c] = ((left + 3 * end + 8) >> 4) as u8;
    }
}

// ---------------------------------------------------------------------------------------
// 2. RGB → HSV
// ---------------------------------------------------------------------------------------

/// Largest 8-bit hue (179 = 358°).
pub const HUE_MAX: u8 = 179;

/// `⌊x⌋` for `0 ≤ x < 2²²` that is an integer or at least 1/1024 away from one, without a
/// float → int cast (Rust's saturating casts cost as much as the rest of [`hsv_of_rgb`]):
/// `x − (½ − 1/1024)` is then more than 1/1024 away from a half-integer and rounds to
/// `⌊x⌋`; adding 1.5 · 2²³ makes the FPU do that rounding, and the integer sits in the low
/// mantissa bits.
#[inline(always)]
fn floor_near_integer(x: f32) -> u32 {
    const MAGIC: f32 = 12_582_912.0; // 1.5 · 2^23
    ((x - 0.499_023_44) + MAGIC)
        .to_bits()
        .wrapping_sub(MAGIC.to_bits())
}

/// HSV of one RGB pixel in OpenCV's 8-bit convention; see [`rgb_to_hsv`] for the formulas.
#[inline(always)]
pub fn hsv_of_rgb(rgb: [u8; 3]) -> [u8; 3] {
    // Every intermediate is below 2^19 in magnitude (channels ≤ 255), so the wrapping
    // operations never wrap: they only spare the overflow checks of builds with
    // `overflow-checks` (the tests' and xtask's profile), which made this 2.6× slower.
    let [r, g, b] = rgb.map(i32::from);
    let v = r.max(g).max(b);
    let diff = v.wrapping_sub(r.min(g).min(b));
    let (add, sub, mul) = (i32::wrapping_add, i32::wrapping_sub, i32::wrapping_mul);
    // Branch-free sector choice (R wins ties, then G), as OpenCV does: on noisy pixels a
    // branch would be mispredicted half of the time.
    let is_r = -i32::from(v == r);
    let is_g = -i32::from(v == g) & !is_r;
    let num = (is_r & sub(g, b))
        | (is_g & add(sub(b, r), mul(2, diff)))
        | (!(is_r | is_g) & add(sub(r, g), mul(4, diff)));
    // Both quotients are correctly rounded f32 divisions of integers below 2^24 with a
    // divisor of at most 510: when not an integer the exact quotient is at least 1/510 away
    // from one, far more than the f32 error (< 2e-5), so `floor_near_integer` gives the
    // exact floor (checked over all 2^24 colours by the tests).
    let s = floor_near_integer(add(mul(510, diff), v) as f32 / mul(2, v).max(1) as f32);
    let h =
        floor_near_integer(add(mul(60, num), mul(361, diff)) as f32 / mul(2, diff).max(1) as f32);
    let h = h.wrapping_sub(180 * u32::from(h >= 180));
    [h as u8, s as u8, v as u8]
}

/// RGB → HSV in OpenCV's 8-bit convention (`cv::cvtColor(…, COLOR_RGB2HSV)` on `CV_8U`),
/// pixel by pixel. With `V = max(R, G, B)`, `Δ = V − min(R, G, B)` (integers):
///
/// * `V` = `max(R, G, B)`;
/// * `S` = `round(255 · Δ / V)` = `⌊(510·Δ + V) / (2·V)⌋`, and `0` if `V = 0`;
/// * `H` (degrees / 2, in `0..=179`) = `round(30 · n / Δ)`, plus 180 if that is negative,
///   where `n = G − B` if `V = R`; else `n = B − R + 2Δ` if `V = G`; else `n = R − G + 4Δ`
///   (so `R` wins ties, then `G`: the order OpenCV uses). Computed as
///   `⌊(60·n + 361·Δ) / (2·Δ)⌋ mod 180`, and `H = 0` if `Δ = 0` (gray).
///
/// `round` is round-half-up (`⌊x + ½⌋`) of the exact rational value. OpenCV computes the
/// same quotients with 12-bit fixed-point reciprocal tables, whose error moves results
/// near a half-integer by one: over all 2²⁴ colours 2.4 % differ from OpenCV by exactly 1
/// in H or S (1.7 % in H), none by more (checked exhaustively by the crate's tests).
/// `dst` is resized to `src`'s size.
///
/// # Errors
/// [`Error::Empty`] if `src` is the empty placeholder image.
pub fn rgb_to_hsv(src: &RgbImage, dst: &mut HsvImage) -> Result<()> {
    let (w, h) = src.check_input("rgb_to_hsv input")?;
    dst.resize_to(w, h)?;
    let (pixels, _) = src.as_slice().as_chunks::<3>();
    let (out, _) = dst.samples_mut().as_chunks_mut::<3>();
    for (o, &p) in out.iter_mut().zip(pixels) {
        *o = hsv_of_rgb(p);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// 3. Fixed-interval colour segmentation
// ---------------------------------------------------------------------------------------

/// A fixed interval in 8-bit HSV space (OpenCV convention, see [`rgb_to_hsv`]); all bounds
/// are inclusive. The hue interval may wrap around red: `h_min > h_max` means
/// `[h_min, 179] ∪ [0, h_max]`. A pixel is inside when its hue, saturation and value all are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct HsvInterval {
    /// Lowest hue, `0..=179`.
    pub h_min: u8,
    /// Highest hue, `0..=179` (below `h_min` for an interval that wraps around 0).
    pub h_max: u8,
    /// Lowest saturation.
    pub s_min: u8,
    /// Highest saturation (≥ `s_min`).
    pub s_max: u8,
    /// Lowest value.
    pub v_min: u8,
    /// Highest value (≥ `v_min`).
    pub v_max: u8,
}

impl HsvInterval {
    /// A checked interval (see [`HsvInterval::check`]).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] as [`HsvInterval::check`].
    pub fn new(h_min: u8, h_max: u8, s_min: u8, s_max: u8, v_min: u8, v_max: u8) -> Result<Self> {
        let interval = Self {
            h_min,
            h_max,
            s_min,
            s_max,
            v_min,
            v_max,
        };
        interval.check()?;
        Ok(interval)
    }

    /// A typical skin interval: `H ∈ [0, 25]` (0°–50°, red to orange-yellow), `S ∈ [48, 220]`,
    /// `V ∈ [60, 255]`. It contains light and dark skin tones under white light (e.g.
    /// RGB (224, 172, 140) → HSV (11, 96, 224); RGB (141, 85, 36) → HSV (14, 190, 141)) and
    /// rejects grays (`S < 48`), very dark pixels and fully saturated reds and oranges.
    pub const fn skin() -> Self {
        Self {
            h_min: 0,
            h_max: 25,
            s_min: 48,
            s_max: 220,
            v_min: 60,
            v_max: 255,
        }
    }

    /// A solid-coloured shirt: hue `hue ± hue_tolerance` (wrapping around red when needed),
    /// `S ∈ [80, 255]` and `V ∈ [40, 255]`, which accepts the shirt's shaded parts but not
    /// grays or black. The default foreground of [`PipelineParams`] is `shirt(120, 15)`
    /// (blue: 210°–270°).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for `hue > 179` or `hue_tolerance > 89` (which would
    /// accept every hue).
    pub fn shirt(hue: u8, hue_tolerance: u8) -> Result<Self> {
        if hue > HUE_MAX {
            return Err(Error::InvalidParameter {
                name: "hue",
                value: f64::from(hue),
                reason: "8-bit hue must be in 0..=179 (degrees / 2)",
            });
        }
        if hue_tolerance > 89 {
            return Err(Error::InvalidParameter {
                name: "hue_tolerance",
                value: f64::from(hue_tolerance),
                reason: "must be at most 89 (a larger tolerance accepts every hue)",
            });
        }
        let (hue, tol) = (i32::from(hue), i32::from(hue_tolerance));
        let wrap = |h: i32| h.rem_euclid(180) as u8;
        Self::new(wrap(hue - tol), wrap(hue + tol), 80, 255, 40, 255)
    }

    /// Checks the interval.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `h_min` or `h_max` exceeds 179, `s_min > s_max` or
    /// `v_min > v_max` (an empty interval).
    pub fn check(&self) -> Result<()> {
        let hue = |name: &'static str, h: u8| {
            if h > HUE_MAX {
                Err(Error::InvalidParameter {
                    name,
                    value: f64::from(h),
                    reason: "8-bit hue must be in 0..=179 (degrees / 2)",
                })
            } else {
                Ok(())
            }
        };
        hue("h_min", self.h_min)?;
        hue("h_max", self.h_max)?;
        if self.s_min > self.s_max {
            return Err(Error::InvalidParameter {
                name: "s_min",
                value: f64::from(self.s_min),
                reason: "must not exceed s_max (empty saturation interval)",
            });
        }
        if self.v_min > self.v_max {
            return Err(Error::InvalidParameter {
                name: "v_min",
                value: f64::from(self.v_min),
                reason: "must not exceed v_max (empty value interval)",
            });
        }
        Ok(())
    }

    /// Whether the hue interval wraps around 0 (`h_min > h_max`).
    pub fn wraps(&self) -> bool {
        self.h_min > self.h_max
    }

    /// Whether the HSV pixel `[h, s, v]` lies inside the interval.
    #[inline(always)]
    pub fn contains(&self, hsv: [u8; 3]) -> bool {
        let [h, s, v] = hsv;
        let hue = if self.wraps() {
            (h >= self.h_min) | (h <= self.h_max)
        } else {
            (h >= self.h_min) & (h <= self.h_max)
        };
        hue & (s >= self.s_min) & (s <= self.s_max) & (v >= self.v_min) & (v <= self.v_max)
    }
}

/// `255` if `inside`, else `0`.
#[inline(always)]
fn mask(inside: bool) -> u8 {
    0u8.wrapping_sub(u8::from(inside))
}

/// Per-channel membership tables of up to 8 intervals: bit `i` of `lut[c][x]` says whether
/// channel value `x` of channel `c` (H, S, V) lies inside interval `i`. A pixel lies inside
/// interval `i` iff bit `i` of `lut[0][h] & lut[1][s] & lut[2][v]` is set: three lookups
/// per pixel, no branches, and a wrapping hue interval costs nothing extra (measured
/// faster than six comparisons on interleaved pixels, which do not vectorise).
fn interval_luts(intervals: &[&HsvInterval]) -> [[u8; 256]; 3] {
    let mut lut = [[0u8; 256]; 3];
    for (bit, iv) in intervals.iter().enumerate().take(8) {
        let flag = 1u8 << bit;
        for x in 0..=255u8 {
            let i = usize::from(x);
            let hue = if iv.wraps() {
                x >= iv.h_min || x <= iv.h_max
            } else {
                x >= iv.h_min && x <= iv.h_max
            };
            if hue {
                lut[0][i] |= flag;
            }
            if (iv.s_min..=iv.s_max).contains(&x) {
                lut[1][i] |= flag;
            }
            if (iv.v_min..=iv.v_max).contains(&x) {
                lut[2][i] |= flag;
            }
        }
    }
    lut
}

/// Fixed-interval colour segmentation: `dst` is 255 where the HSV pixel lies inside
/// `interval` (see [`HsvInterval::contains`]) and 0 elsewhere; it is resized to `hsv`'s
/// size.
///
/// # Errors
/// [`Error::Empty`] for the empty placeholder image, [`Error::InvalidParameter`] for an
/// interval that fails [`HsvInterval::check`].
pub fn segment(hsv: &HsvImage, interval: &HsvInterval, dst: &mut GrayImage) -> Result<()> {
    interval.check()?;
    let (w, h) = hsv.check_input("segment input")?;
    dst.resize_to(w, h)?;
    let [lh, ls, lv] = interval_luts(&[interval]);
    let (pixels, _) = hsv.as_slice().as_chunks::<3>();
    for (o, &[h, s, v]) in dst.samples_mut().iter_mut().zip(pixels) {
        *o = 0u8.wrapping_sub(lh[usize::from(h)] & ls[usize::from(s)] & lv[usize::from(v)]);
    }
    Ok(())
}

/// The pipeline's segmentation stage: the skin mask (`params.skin`) and the foreground
/// mask (`params.foreground`, united with the skin mask if
/// `params.foreground_includes_skin`) in one pass over the HSV image. Equal to two
/// [`segment`] calls followed by `foreground |= skin`; both outputs are resized to `hsv`'s
/// size.
///
/// # Errors
/// [`Error::Empty`] for the empty placeholder image, [`Error::InvalidParameter`] for an
/// interval that fails [`HsvInterval::check`].
pub fn segment_skin_and_foreground(
    hsv: &HsvImage,
    params: &PipelineParams,
    skin: &mut GrayImage,
    foreground: &mut GrayImage,
) -> Result<()> {
    params.skin.check()?;
    params.foreground.check()?;
    let (w, h) = hsv.check_input("segment input")?;
    skin.resize_to(w, h)?;
    foreground.resize_to(w, h)?;
    let [lh, ls, lv] = interval_luts(&[&params.skin, &params.foreground]);
    // Bit 0 = skin, bit 1 = foreground colour; `fg_bits` selects what makes foreground.
    let fg_bits = if params.foreground_includes_skin {
        0b11
    } else {
        0b10
    };
    let (pixels, _) = hsv.as_slice().as_chunks::<3>();
    for ((sk, fg), &[h, s, v]) in skin
        .samples_mut()
        .iter_mut()
        .zip(foreground.samples_mut().iter_mut())
        .zip(pixels)
    {
        let code = lh[usize::from(h)] & ls[usize::from(s)] & lv[usize::from(v)];
        *sk = mask(code & 0b01 != 0);
        *fg = mask(code & fg_bits != 0);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// 4. Binary gradient
// ---------------------------------------------------------------------------------------

/// The paper's "simple combination of a 2×1 and a 1×2 gradient operator" on a binarised
/// image: `dst(x, y) = 255` where `src(x, y)` differs from its right neighbour
/// `src(x+1, y)` or its lower neighbour `src(x, y+1)`, else 0. Outside the image the
/// neighbour is the pixel itself (no edge along the image border).
///
/// **Side of the boundary.** The marked pixel is always the left / upper pixel of a
/// differing pair, whether it is foreground or background: a boundary between columns `x`
/// and `x+1` marks column `x`, one between rows `y` and `y+1` marks row `y`. The true
/// boundary lies half a pixel right of / below the marks, so the gradient map is biased by
/// `(−½, −½)` px — well below its blur (σ = 1.5 px by default). A single foreground pixel
/// marks itself and its left and upper neighbours. Works on any 8-bit image (any
/// difference counts), `dst` is resized to `src`'s size.
///
/// # Errors
/// [`Error::Empty`] if `src` is the empty placeholder image.
pub fn binary_gradient(src: &GrayImage, dst: &mut GrayImage) -> Result<()> {
    let (w, h) = src.check_input("binary_gradient input")?;
    dst.resize_to(w, h)?;
    let s = src.as_slice();
    for (y, out) in dst.samples_mut().chunks_exact_mut(w).enumerate() {
        let cur = &s[y * w..(y + 1) * w];
        let (out_head, out_last) = out.split_at_mut(w - 1);
        let (cur_head, cur_right) = (&cur[..w - 1], &cur[1..]);
        if y + 1 < h {
            let next = &s[(y + 1) * w..(y + 2) * w];
            for (((o, &a), &r), &d) in out_head.iter_mut().zip(cur_head).zip(cur_right).zip(next) {
                *o = mask((a != r) | (a != d));
            }
            out_last[0] = mask(cur[w - 1] != next[w - 1]);
        } else {
            for ((o, &a), &r) in out_head.iter_mut().zip(cur_head).zip(cur_right) {
                *o = mask(a != r);
            }
            out_last[0] = 0;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// 5. Gradient map
// ---------------------------------------------------------------------------------------

/// Largest accepted [`GradientMapParams::radius`].
pub const MAX_GRADIENT_RADIUS: usize = 32;

/// Settings of the spread gradient map ([`GradientMapFilter`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GradientMapParams {
    /// Standard deviation of the separable Gaussian blur, pixels (> 0).
    pub sigma_px: f64,
    /// Half-width of the kernel, pixels (`1..=MAX_GRADIENT_RADIUS`): the kernel has
    /// `2 * radius + 1` taps and the map is exactly 0 farther than `radius` pixels (in x or
    /// y) from every gradient pixel.
    pub radius: usize,
}

impl Default for GradientMapParams {
    /// σ = 1.5 px with radius 4 (≈ 2.7 σ, the dropped tail weighs < 3 % of the centre) for
    /// 320×240 images: a projected edge within ≈ 1.5 px of a gradient pixel still scores
    /// ≈ 0.6, one 4 px away ≈ 0.03, one 5 px away 0.
    fn default() -> Self {
        Self {
            sigma_px: 1.5,
            radius: 4,
        }
    }
}

impl GradientMapParams {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a NaN or infinite `sigma_px`, [`Error::InvalidParameter`]
    /// for `sigma_px ≤ 0` or a radius outside `1..=MAX_GRADIENT_RADIUS`.
    pub fn check(&self) -> Result<()> {
        if !self.sigma_px.is_finite() {
            return Err(Error::NonFinite {
                what: "GradientMapParams::sigma_px",
                index: 0,
                value: self.sigma_px,
            });
        }
        if !(self.sigma_px > 0.0) {
            return Err(Error::InvalidParameter {
                name: "sigma_px",
                value: self.sigma_px,
                reason: "must be positive",
            });
        }
        if !(1..=MAX_GRADIENT_RADIUS).contains(&self.radius) {
            return Err(Error::InvalidParameter {
                name: "radius",
                value: self.radius as f64,
                reason: "must be in 1..=32 pixels",
            });
        }
        Ok(())
    }

    /// The normalised half kernel `k[0..=radius]`: `k[d] ∝ exp(−d² / 2σ²)` with
    /// `k[0] + 2 Σ_{d≥1} k[d] = 1` (computed in f64).
    ///
    /// # Errors
    /// As [`GradientMapParams::check`].
    pub fn half_kernel(&self) -> Result<Vec<f64>> {
        self.check()?;
        let two_s2 = 2.0 * self.sigma_px * self.sigma_px;
        let raw: Vec<f64> = (0..=self.radius)
            .map(|d| (-((d * d) as f64) / two_s2).exp())
            .collect();
        let sum = raw[0] + 2.0 * raw[1..].iter().sum::<f64>();
        Ok(raw.into_iter().map(|k| k / sum).collect())
    }
}

/// The spread gradient map (Deutscher et al. 2000, §II-A of the paper) with its scratch
/// buffer, reusable across frames.
///
/// The binary gradient image `G` (0 / 255) is blurred by the separable Gaussian of
/// [`GradientMapParams`] (borders replicated) and remapped to `[0, 1]` by a fixed,
/// image-independent factor: `map = min(1, (k ⊛ G) / (255 · k[0]))`, where `k[0]` is the
/// centre weight of the normalised 1-D kernel. `255 · k[0]` is the blurred response *on* an
/// infinite straight line of 255s (along the line the 1-D blur sees a constant 255;
/// across it only the centre tap hits the line), so a pixel on an ideal straight
/// horizontal or vertical edge maps to 1 (up to f32 rounding) and a pixel `d ≤ radius`
/// pixels beside it to `exp(−d² / 2σ²)`. Isolated gradient pixels map below 1 (to `k[0]`);
/// corners, diagonal staircases and parallel edges closer than the kernel may exceed the
/// line response and are clamped to 1.
#[derive(Debug, Clone)]
pub struct GradientMapFilter {
    params: GradientMapParams,
    /// Horizontal half kernel, premultiplied by `1 / (255 · k[0])`.
    horizontal: Vec<f32>,
    /// Vertical half kernel (normalised).
    vertical: Vec<f32>,
    /// Horizontal pass result, `width * height`.
    scratch: Vec<f32>,
    /// One input row converted to f32, `width`.
    row: Vec<f32>,
}

impl GradientMapFilter {
    /// A filter for `params` (its scratch buffer grows on first use).
    ///
    /// # Errors
    /// As [`GradientMapParams::check`].
    pub fn new(params: GradientMapParams) -> Result<Self> {
        let k = params.half_kernel()?;
        let scale = 1.0 / (255.0 * k[0]);
        Ok(Self {
            params,
            horizontal: k.iter().map(|&v| (v * scale) as f32).collect(),
            vertical: k.iter().map(|&v| v as f32).collect(),
            scratch: Vec::new(),
            row: Vec::new(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &GradientMapParams {
        &self.params
    }

    /// Computes the gradient map of `grad` into `dst` (resized to `grad`'s size).
    ///
    /// # Errors
    /// [`Error::Empty`] if `grad` is the empty placeholder image.
    pub fn apply(&mut self, grad: &GrayImage, dst: &mut FloatImage) -> Result<()> {
        let (w, h) = grad.check_input("gradient_map input")?;
        dst.resize_to(w, h)?;
        self.scratch.resize(w * h, 0.0);
        self.row.resize(w, 0.0);
        let r = self.params.radius;

        // Horizontal pass into the scratch buffer. Interior columns [lo, hi) have all taps
        // inside the row: one vectorised multiply-add sweep per tap pair; the `r` columns at
        // each end clamp their taps (replicated border).
        let hk = &self.horizontal;
        let (lo, hi) = if w > 2 * r { (r, w - r) } else { (w, w) };
        let rowf = &mut self.row;
        for (src, out) in grad
            .as_slice()
            .chunks_exact(w)
            .zip(self.scratch.chunks_exact_mut(w))
        {
            for (f, &c) in rowf.iter_mut().zip(src) {
                *f = f32::from(c);
            }
            if hi > lo {
                let m = hi - lo;
                let o = &mut out[lo..hi];
                for (o, &c) in o.iter_mut().zip(&rowf[lo..hi]) {
                    *o = hk[0] * c;
                }
                for (d, &k) in hk.iter().enumerate().skip(1) {
                    let left = &rowf[lo - d..lo - d + m];
                    let right = &rowf[lo + d..lo + d + m];
                    for ((o, &a), &b) in o.iter_mut().zip(left).zip(right) {
                        *o += k * (a + b);
                    }
                }
            }
            for x in (0..lo).chain(hi..w) {
                let at = |x: isize| rowf[x.clamp(0, w as isize - 1) as usize];
                let xi = x as isize;
                let mut acc = hk[0] * at(xi);
                for (d, &k) in hk.iter().enumerate().skip(1) {
                    acc += k * (at(xi - d as isize) + at(xi + d as isize));
                }
                out[x] = acc;
            }
        }

        // Vertical pass (rows clamped), then clamp to 1.
        let vk = &self.vertical;
        let s = &self.scratch;
        let row = |y: usize| &s[y * w..(y + 1) * w];
        for (y, out) in dst.samples_mut().chunks_exact_mut(w).enumerate() {
            for (o, &c) in out.iter_mut().zip(row(y)) {
                *o = vk[0] * c;
            }
            for (d, &k) in vk.iter().enumerate().skip(1) {
                let up = row(y.saturating_sub(d));
                let down = row((y + d).min(h - 1));
                for ((o, &a), &b) in out.iter_mut().zip(up).zip(down) {
                    *o += k * (a + b);
                }
            }
            for o in out.iter_mut() {
                *o = o.min(1.0);
            }
        }
        Ok(())
    }
}

/// One-off [`GradientMapFilter`]: builds the filter (allocating its kernel and scratch
/// buffer) and applies it. Use a [`GradientMapFilter`] or a [`Pipeline`] for repeated
/// frames.
///
/// # Errors
/// As [`GradientMapFilter::new`] and [`GradientMapFilter::apply`].
pub fn gradient_map(
    grad: &GrayImage,
    dst: &mut FloatImage,
    params: &GradientMapParams,
) -> Result<()> {
    GradientMapFilter::new(*params)?.apply(grad, dst)
}

// ---------------------------------------------------------------------------------------
// 6. The pipeline
// ---------------------------------------------------------------------------------------

/// Settings of the [`Pipeline`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PipelineParams {
    /// Skin-colour interval (hands and head); default [`HsvInterval::skin`].
    pub skin: HsvInterval,
    /// Foreground (shirt) colour interval; default [`HsvInterval::shirt`]`(120, 15)` (blue).
    pub foreground: HsvInterval,
    /// Whether the foreground mask whose edges form the gradient image is shirt **or**
    /// skin (default `true`): the body's silhouette includes the bare hands and head, so
    /// their outline belongs to the edges the model's projected silhouette should meet.
    /// With `false` the foreground is the shirt alone.
    pub foreground_includes_skin: bool,
    /// Spread gradient map settings.
    pub gradient: GradientMapParams,
}

impl Default for PipelineParams {
    fn default() -> Self {
        Self {
            skin: HsvInterval::skin(),
            foreground: HsvInterval {
                h_min: 105,
                h_max: 135,
                s_min: 80,
                s_max: 255,
                v_min: 40,
                v_max: 255,
            },
            foreground_includes_skin: true,
            gradient: GradientMapParams::default(),
        }
    }
}

impl PipelineParams {
    /// Checks both intervals and the gradient map settings.
    ///
    /// # Errors
    /// As [`HsvInterval::check`] and [`GradientMapParams::check`].
    pub fn check(&self) -> Result<()> {
        self.skin.check()?;
        self.foreground.check()?;
        self.gradient.check()
    }
}

/// Wall-clock time of each stage of the last [`Pipeline::process`] call (Table I of the
/// paper lists smoothing, HSV, segmentation and gradients per image pair).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StageTimings {
    /// 3×3 Gaussian smoothing.
    pub smoothing: Duration,
    /// RGB → HSV.
    pub hsv: Duration,
    /// Skin and foreground segmentation (including the union with skin).
    pub segmentation: Duration,
    /// Binary gradient of the foreground.
    pub gradient: Duration,
    /// Blurred, remapped gradient map.
    pub gradient_map: Duration,
}

impl StageTimings {
    /// Sum of all stages.
    pub fn total(&self) -> Duration {
        self.smoothing + self.hsv + self.segmentation + self.gradient + self.gradient_map
    }
}

impl std::ops::Add for StageTimings {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            smoothing: self.smoothing + o.smoothing,
            hsv: self.hsv + o.hsv,
            segmentation: self.segmentation + o.segmentation,
            gradient: self.gradient + o.gradient,
            gradient_map: self.gradient_map + o.gradient_map,
        }
    }
}

impl std::ops::AddAssign for StageTimings {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// The image processing line of Fig. 3 for one camera, with every buffer it needs. Use
/// one `Pipeline` per camera of the stereo pair.
///
/// [`Pipeline::process`] runs smoothing → HSV → skin and foreground segmentation → binary
/// gradient of the foreground → gradient map. Buffers are resized only when the image size
/// changes, so processing a sequence allocates only on the first frame. Until the first
/// `process` call every accessor returns an empty 0×0 image.
#[derive(Debug, Clone)]
pub struct Pipeline {
    params: PipelineParams,
    smoothed: RgbImage,
    hsv: HsvImage,
    skin: GrayImage,
    foreground: GrayImage,
    gradient: GrayImage,
    gradient_map: FloatImage,
    filter: GradientMapFilter,
    timings: StageTimings,
}

impl Pipeline {
    /// A pipeline with checked settings (buffers are allocated on the first frame).
    ///
    /// # Errors
    /// As [`PipelineParams::check`].
    pub fn new(params: PipelineParams) -> Result<Self> {
        params.check()?;
        Ok(Self {
            params,
            smoothed: RgbImage::default(),
            hsv: HsvImage::default(),
            skin: GrayImage::default(),
            foreground: GrayImage::default(),
            gradient: GrayImage::default(),
            gradient_map: FloatImage::default(),
            filter: GradientMapFilter::new(params.gradient)?,
            timings: StageTimings::default(),
        })
    }

    /// The settings.
    pub fn params(&self) -> &PipelineParams {
        &self.params
    }

    /// Processes one image and records the stage timings.
    ///
    /// # Errors
    /// [`Error::Empty`] if `rgb` is the empty placeholder image (the buffers are then left
    /// as they were).
    pub fn process(&mut self, rgb: &RgbImage) -> Result<()> {
        rgb.check_input("Pipeline::process input")?;
        let t0 = Instant::now();
        gaussian_3x3(rgb, &mut self.smoothed)?;
        let t1 = Instant::now();
        rgb_to_hsv(&self.smoothed, &mut self.hsv)?;
        let t2 = Instant::now();
        segment_skin_and_foreground(
            &self.hsv,
            &self.params,
            &mut self.skin,
            &mut self.foreground,
        )?;
        let t3 = Instant::now();
        binary_gradient(&self.foreground, &mut self.gradient)?;
        let t4 = Instant::now();
        self.filter.apply(&self.gradient, &mut self.gradient_map)?;
        let t5 = Instant::now();
        self.timings = StageTimings {
            smoothing: t1 - t0,
            hsv: t2 - t1,
            segmentation: t3 - t2,
            gradient: t4 - t3,
            gradient_map: t5 - t4,
        };
        Ok(())
    }

    /// The smoothed RGB image.
    pub fn smoothed(&self) -> &RgbImage {
        &self.smoothed
    }

    /// The HSV image of the smoothed image.
    pub fn hsv(&self) -> &HsvImage {
        &self.hsv
    }

    /// The skin mask (255 = skin).
    pub fn skin(&self) -> &GrayImage {
        &self.skin
    }

    /// The foreground mask whose edges form the gradient image (255 = foreground): the
    /// shirt, or shirt ∪ skin with [`PipelineParams::foreground_includes_skin`].
    pub fn foreground(&self) -> &GrayImage {
        &self.foreground
    }

    /// The binary gradient of the foreground (see [`binary_gradient`]).
    pub fn gradient(&self) -> &GrayImage {
        &self.gradient
    }

    /// The gradient map in `[0, 1]` (see [`GradientMapFilter`]).
    pub fn gradient_map(&self) -> &FloatImage {
        &self.gradient_map
    }

    /// Stage timings of the last successful [`Pipeline::process`] (zero before the first).
    pub fn timings(&self) -> StageTimings {
        self.timings
    }
}
