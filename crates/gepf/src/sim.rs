//! Synthetic depth data (§5): the z-buffer of the body model seen by one camera of a
//! stereo view, subsampled to about [`DepthParams::target_points`] points, with
//! Gaussian noise of configurable depth and lateral standard deviations.
//!
//! [`DepthSensor::capture`] ray-casts the model with `robot-model`'s renderer (exact
//! hits on the link shapes, per pixel the first surface and its link), keeps each body
//! pixel with probability `target / body pixels` (seeded), and moves each kept point in
//! the camera frame by `N(0, σ_lateral²)` along x and y and `N(0, σ_depth²)` along z
//! (the viewing direction: stereo depth is noisy along it). The paper's §5 setting is
//! σ_depth = 15 cm, σ_lateral = 1 cm, ≈ 10 000 points of which ≈ 750 on the arm.
//! Parameters are documented in `docs/grest2007-depth-sequences.md`.

use crate::error::{Error, Result};
use nalgebra::{Isometry3, Point3, Vector3};
use oac_core::{Camera, Intrinsics};
use rand::RngExt;
use rand_distr::{Distribution, StandardNormal};
use robot_model::render::LABEL_BODY;
use robot_model::{Model, Renderer, Scene, State, ViewBuffers};
use serde::{Deserialize, Serialize};

/// Settings of a [`DepthSensor`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DepthParams {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Focal length (px); the principal point is the image centre.
    pub focal_px: f64,
    /// Expected number of points per frame (body pixels are kept with probability
    /// `target_points / body pixels`, at most 1).
    pub target_points: usize,
    /// Standard deviation of the noise along the camera's z (m).
    pub depth_sigma_m: f64,
    /// Standard deviation of the noise along the camera's x and y (m).
    pub lateral_sigma_m: f64,
}

impl Default for DepthParams {
    /// The paper's §5: 10 000 points, σ_depth = 15 cm, σ_lateral = 1 cm, from a
    /// 512 × 512 view (the §6 stereo images' size) with f = 600 px.
    fn default() -> Self {
        Self {
            width: 512,
            height: 512,
            focal_px: 600.0,
            target_points: 10_000,
            depth_sigma_m: 0.15,
            lateral_sigma_m: 0.01,
        }
    }
}

impl DepthParams {
    /// [`Error::InvalidParameter`] for a zero size, a non-positive focal length, zero
    /// points or negative / non-finite noise.
    pub fn check(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            return Err(Error::InvalidParameter {
                name: "width × height",
                value: f64::from(self.width) * f64::from(self.height),
                reason: "must be positive",
            });
        }
        if !(self.focal_px.is_finite() && self.focal_px > 0.0) {
            return Err(Error::InvalidParameter {
                name: "focal_px",
                value: self.focal_px,
                reason: "must be finite and positive",
            });
        }
        if self.target_points == 0 {
            return Err(Error::InvalidParameter {
                name: "target_points",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        for (name, v) in [
            ("depth_sigma_m", self.depth_sigma_m),
            ("lateral_sigma_m", self.lateral_sigma_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and non-negative",
                });
            }
        }
        Ok(())
    }
}

/// One captured frame's points.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DepthFrame {
    /// The noisy points (world frame, m).
    pub points: Vec<Point3<f64>>,
    /// The link each point was rendered on (ground truth, for reports).
    pub links: Vec<usize>,
    /// Body pixels in the image before subsampling.
    pub body_pixels: usize,
}

/// A depth camera looking at a body model (module docs).
#[derive(Debug, Clone)]
pub struct DepthSensor {
    params: DepthParams,
    scene: Scene,
    renderer: Renderer,
    camera: Camera,
    buffers: ViewBuffers,
}

impl DepthSensor {
    /// A sensor at `world_from_camera` (camera frame: x right, y down, z forward) for
    /// `model`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings; camera or model errors.
    pub fn new(
        model: Model,
        params: DepthParams,
        world_from_camera: Isometry3<f64>,
    ) -> Result<Self> {
        params.check()?;
        let k = Intrinsics::new(
            params.focal_px,
            params.focal_px,
            0.5 * f64::from(params.width - 1),
            0.5 * f64::from(params.height - 1),
        )?;
        let camera = Camera::new(k, params.width, params.height, world_from_camera)?;
        let scene = Scene::new(model)?;
        let renderer = Renderer::new(&scene);
        Ok(Self {
            params,
            scene,
            renderer,
            camera,
            buffers: ViewBuffers::new(),
        })
    }

    /// A camera at `eye` looking at `target` with the world's z up (the image's y down).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `eye` and `target` coincide or the view is
    /// vertical.
    pub fn look_at(eye: Point3<f64>, target: Point3<f64>) -> Result<Isometry3<f64>> {
        let forward = target - eye;
        let up = Vector3::z();
        if !(forward.norm() > 1e-9) || forward.normalize().cross(&up).norm() < 1e-6 {
            return Err(Error::InvalidParameter {
                name: "look_at direction",
                value: forward.norm(),
                reason: "eye and target must differ and the view must not be vertical",
            });
        }
        let z = forward.normalize();
        let x = z.cross(&up).normalize();
        let y = z.cross(&x);
        let r = nalgebra::Rotation3::from_basis_unchecked(&[x, y, z]);
        Ok(Isometry3::from_parts(
            nalgebra::Translation3::from(eye.coords),
            nalgebra::UnitQuaternion::from_rotation_matrix(&r),
        ))
    }

    /// The settings.
    pub fn params(&self) -> &DepthParams {
        &self.params
    }

    /// The camera.
    pub fn camera(&self) -> &Camera {
        &self.camera
    }

    /// The body model.
    pub fn model(&self) -> &Model {
        self.scene.model()
    }

    /// Renders the body in `state` and writes the subsampled noisy points into `out`;
    /// every random draw comes from `rng`.
    ///
    /// # Errors
    /// Renderer errors (a state of another model, non-finite poses).
    pub fn capture<R: rand::Rng + ?Sized>(
        &mut self,
        state: &State,
        rng: &mut R,
        out: &mut DepthFrame,
    ) -> Result<()> {
        self.renderer
            .render(&self.scene, state, &self.camera, &mut self.buffers)?;
        out.points.clear();
        out.links.clear();
        let labels = self.buffers.label();
        out.body_pixels = labels.iter().filter(|&&l| l == LABEL_BODY).count();
        if out.body_pixels == 0 {
            return Ok(());
        }
        let keep = (self.params.target_points as f64 / out.body_pixels as f64).min(1.0);
        let camera_from_world = self.camera.world_from_camera().inverse();
        let world_from_camera = *self.camera.world_from_camera();
        let (sd, sl) = (self.params.depth_sigma_m, self.params.lateral_sigma_m);
        for (i, &label) in labels.iter().enumerate() {
            if label != LABEL_BODY || rng.random::<f64>() >= keep {
                continue;
            }
            let (Some(p), Some(&link)) = (self.buffers.point().get(i), self.buffers.part().get(i))
            else {
                continue;
            };
            let mut c = camera_from_world * p;
            let (nx, ny, nz): (f64, f64, f64) = (
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
                StandardNormal.sample(rng),
            );
            c.x += sl * nx;
            c.y += sl * ny;
            c.z += sd * nz;
            out.points.push(world_from_camera * c);
            out.links.push(link as usize);
        }
        Ok(())
    }
}
