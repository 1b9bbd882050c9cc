//! A depth-map likelihood for the particle weights (beyond the paper, which weighs
//! each particle by its closest-point residual, §4.3 step 5).
//!
//! With strongly anisotropic sensor noise (the §5 data: σ_depth = 15 cm, σ_lateral =
//! 1 cm) the closest-point residual mixes a precise signal (where the body is in the
//! image) with a very noisy one (how far away it is), and the least-squares optimum is
//! biased; the residual then often prefers a wrong hypothesis. A sensor model that
//! follows the camera's rays keeps the two apart. Per cell `c` of a coarse image of the
//! sensor's camera (`downsample` × `downsample` pixels), with `n_c` observed points of
//! mean camera depth `z̄_c`, and the hypothesis rendered into the same image
//! (`robot_model::Renderer`, body or background, depth `ẑ_c`):
//!
//! ```text
//! cost_c = min(n_c (z̄_c − ẑ_c)² / (2 σ²), depth_cap)   body seen and observed
//!        = mismatch                                     body seen xor observed
//!        = 0                                            neither
//! ln w   = −Σ_c cost_c / temperature
//! ```
//!
//! The first line is the Gaussian log-likelihood of the mean of `n_c` depths with
//! σ = the sensor's σ_depth ([`DepthLikelihoodParams::depth_sigma_m`]), truncated so
//! that one cell at an occluding edge cannot dominate; `mismatch` is the price of a
//! cell the hypothesis' silhouette gets wrong; `temperature` ≥ 1 flattens the weights
//! for the cells' correlated errors (the model's shapes are not the person's).

use crate::error::{Error, Result};
use nalgebra::Point3;
use oac_core::{Camera, Intrinsics};
use robot_model::render::LABEL_BODY;
use robot_model::{Model, Renderer, Scene, State, ViewBuffers};
use serde::{Deserialize, Serialize};

/// Settings of [`DepthLikelihood`] (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthLikelihoodParams {
    /// Pixels per coarse cell along each image axis (≥ 1).
    pub downsample: u32,
    /// σ of the observed depths (m; the sensor's σ_depth, floored by the caller for
    /// noise-free data).
    pub depth_sigma_m: f64,
    /// Cost of a cell seen as body by exactly one of the hypothesis and the data.
    pub mismatch: f64,
    /// Largest depth cost of one cell.
    pub depth_cap: f64,
    /// Divides the summed cost (≥ 1 flattens the weights).
    pub temperature: f64,
}

impl Default for DepthLikelihoodParams {
    /// 4 × 4-pixel cells (≈ 1.3 cm at 2 m with f = 600 px, about the §5 lateral noise),
    /// σ = 15 cm (the §5 sensor), mismatch 2 (one σ_depth-sized depth error costs ½,
    /// a wrong cell 4 times that), cap 8 (a 4σ cell) and temperature 100. The
    /// temperature was chosen on a training variant of the §5 arm run (the motion
    /// played backwards, noise seeds other than the protocol's): over two seeds the
    /// best-weighted hypothesis' mean arm error was 22.1° with 30, 18.2° with 100 and
    /// 21.1° with 300 (gradient tracking 21.2°; the residual likelihood 35.4° on the
    /// first seed).
    fn default() -> Self {
        Self {
            downsample: 4,
            depth_sigma_m: 0.15,
            mismatch: 2.0,
            depth_cap: 8.0,
            temperature: 100.0,
        }
    }
}

impl DepthLikelihoodParams {
    /// [`Error::InvalidParameter`] for a zero `downsample` or a non-positive or
    /// non-finite σ, mismatch, cap or temperature.
    pub fn check(&self) -> Result<()> {
        if self.downsample == 0 {
            return Err(Error::InvalidParameter {
                name: "downsample",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        for (name, v) in [
            ("depth_sigma_m", self.depth_sigma_m),
            ("mismatch", self.mismatch),
            ("depth_cap", self.depth_cap),
            ("temperature", self.temperature),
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
}

/// The observed points binned into the coarse image: per cell the count and the sum
/// of camera depths.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CellObservation {
    count: Vec<u32>,
    depth_sum_m: Vec<f64>,
}

/// Per-thread scratch of [`DepthLikelihood::cost`].
#[derive(Debug, Clone)]
pub struct LikelihoodScratch {
    renderer: Renderer,
    buffers: ViewBuffers,
    state: State,
}

/// The depth-map likelihood of one sensor (module docs).
#[derive(Debug, Clone)]
pub struct DepthLikelihood {
    params: DepthLikelihoodParams,
    camera: Camera,
    scene: Scene,
}

impl DepthLikelihood {
    /// The likelihood for `model` seen by `camera` (the sensor's, full resolution; a
    /// pinhole without distortion).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings or a camera with lens distortion;
    /// model or camera errors.
    pub fn new(model: &Model, camera: &Camera, params: DepthLikelihoodParams) -> Result<Self> {
        params.check()?;
        let coarse = coarse_camera(camera, params.downsample)?;
        Ok(Self {
            params,
            camera: coarse,
            scene: Scene::new(model.clone())?,
        })
    }

    /// The settings.
    pub fn params(&self) -> &DepthLikelihoodParams {
        &self.params
    }

    /// The body model.
    pub fn model(&self) -> &Model {
        self.scene.model()
    }

    /// The coarse camera the hypotheses are rendered into.
    pub fn coarse_camera(&self) -> &Camera {
        &self.camera
    }

    /// Scratch for [`DepthLikelihood::cost`] (one per thread).
    pub fn scratch(&self) -> LikelihoodScratch {
        LikelihoodScratch {
            renderer: Renderer::new(&self.scene),
            buffers: ViewBuffers::new(),
            state: self.scene.model().new_state(),
        }
    }

    /// Bins `points` (world frame) into the coarse image; points behind the camera or
    /// outside the image are ignored.
    pub fn observe(&self, points: &[Point3<f64>], out: &mut CellObservation) {
        let cells = self.camera.width() as usize * self.camera.height() as usize;
        out.count.clear();
        out.count.resize(cells, 0);
        out.depth_sum_m.clear();
        out.depth_sum_m.resize(cells, 0.0);
        let w = self.camera.width() as usize;
        for p in points {
            let Ok(c) = self.camera.camera_from_world(p) else {
                continue;
            };
            let Ok(px) = self.camera.project(p) else {
                continue;
            };
            if c.z <= 0.0 || !self.camera.in_image(&px) {
                continue;
            }
            let (u, v) = (px.x.round() as usize, px.y.round() as usize);
            if let (Some(n), Some(z)) = (
                out.count.get_mut(v * w + u),
                out.depth_sum_m.get_mut(v * w + u),
            ) {
                *n += 1;
                *z += c.z;
            }
        }
    }

    /// `−ln w · temperature`: the summed cell cost of configuration `q` against `obs`
    /// (module docs).
    ///
    /// # Errors
    /// [`Error::DimensionMismatch`] for an observation of another image; kinematics and
    /// renderer errors (a configuration of the wrong length, non-finite values).
    pub fn cost(
        &self,
        q: &[f64],
        obs: &CellObservation,
        scratch: &mut LikelihoodScratch,
    ) -> Result<f64> {
        let cells = self.camera.width() as usize * self.camera.height() as usize;
        if obs.count.len() != cells {
            return Err(Error::DimensionMismatch {
                what: "cell observation",
                expected: cells,
                got: obs.count.len(),
            });
        }
        self.scene.model().forward(q, &mut scratch.state)?;
        scratch.renderer.render(
            &self.scene,
            &scratch.state,
            &self.camera,
            &mut scratch.buffers,
        )?;
        let p = &self.params;
        let s2 = 2.0 * p.depth_sigma_m * p.depth_sigma_m;
        let mut cost = 0.0;
        let cells = scratch
            .buffers
            .label()
            .iter()
            .zip(scratch.buffers.depth_m())
            .zip(obs.count.iter().zip(&obs.depth_sum_m));
        for ((&label, &depth), (&n, &sum)) in cells {
            let body = label == LABEL_BODY;
            cost += match (body, n > 0) {
                (true, true) => {
                    let n = f64::from(n);
                    let r = sum / n - depth;
                    (n * r * r / s2).min(p.depth_cap)
                }
                (true, false) | (false, true) => p.mismatch,
                (false, false) => 0.0,
            };
        }
        Ok(cost)
    }

    /// The log weight `−cost / temperature`.
    ///
    /// # Errors
    /// As [`DepthLikelihood::cost`].
    pub fn log_weight(
        &self,
        q: &[f64],
        obs: &CellObservation,
        scratch: &mut LikelihoodScratch,
    ) -> Result<f64> {
        Ok(-self.cost(q, obs, scratch)? / self.params.temperature)
    }
}

/// `camera` with `downsample` × `downsample` pixels per pixel: coarse pixel `(i, j)`
/// looks through the centre of full pixels `s·i + (s − 1)/2` (same pose).
///
/// # Errors
/// [`Error::InvalidParameter`] for a zero factor or a camera with lens distortion;
/// camera errors.
pub(crate) fn coarse_camera(camera: &Camera, downsample: u32) -> Result<Camera> {
    if downsample == 0 {
        return Err(Error::InvalidParameter {
            name: "downsample",
            value: 0.0,
            reason: "must be at least 1",
        });
    }
    if !camera.intrinsics().is_distortion_free() {
        return Err(Error::InvalidParameter {
            name: "camera distortion k1",
            value: camera.intrinsics().distortion().0,
            reason: "the coarse image needs a pinhole camera",
        });
    }
    let s = f64::from(downsample);
    let (fx, fy) = camera.intrinsics().focal();
    let (cx, cy) = camera.intrinsics().principal_point();
    let k = Intrinsics::new(
        fx / s,
        fy / s,
        (cx - 0.5 * (s - 1.0)) / s,
        (cy - 0.5 * (s - 1.0)) / s,
    )?;
    Ok(Camera::new(
        k,
        camera.width().div_ceil(downsample),
        camera.height().div_ceil(downsample),
        *camera.world_from_camera(),
    )?)
}
