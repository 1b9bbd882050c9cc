//! Projective data association for the descent (beyond the paper's closest points,
//! §4.1): each observed point is matched with the model surface that the camera sees
//! *along its own ray*.
//!
//! The paper matches every observed point with the closest model point in 3-D. With
//! depth noise much larger than the lateral noise (the §5 data: 15 cm against 1 cm) the
//! 3-D nearest surface of a point is often another limb's, and the least-squares
//! optimum is biased. The camera's rays keep the precise lateral position apart from
//! the noisy depth: the hypothesis is rendered into a (coarse) image of the sensor's
//! camera (`robot_model::Renderer`), and an observed point falling on a body pixel is
//! matched with that pixel's first hit (the paper's "visible model points"); a point
//! falling beside the silhouette is matched with the hit of the nearest body pixel
//! within [`ProjectiveParams::search_radius_px`] (8-neighbour wavefront from the
//! silhouette, so "nearest" is in the chessboard metric), or gets no correspondence.
//! A match whose depth differs from the point's by more than
//! [`ProjectiveParams::depth_gate_m`] (about 3 σ_depth: the point lies on a surface the
//! hypothesis hides, e.g. the trunk behind a misplaced arm) falls back to the closest
//! point on the shapes, as in the paper.

use crate::body::{ArticulatedBody, BodyWorkspace};
use crate::error::{Error, Result};
use crate::gauss_newton::Correspondence;
use crate::likelihood::coarse_camera;
use nalgebra::Point3;
use oac_core::Camera;
use robot_model::render::LABEL_BODY;
use robot_model::{Model, Renderer, Scene, ViewBuffers};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// Settings of [`ProjectiveAssociation`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ProjectiveParams {
    /// Sensor pixels per rendered pixel along each axis (≥ 1).
    pub downsample: u32,
    /// Largest distance (rendered pixels) from an observed point's pixel to the body
    /// pixel it is matched with.
    pub search_radius_px: u32,
    /// Largest difference (m) of camera depth between a point and its pixel's hit;
    /// beyond it the closest point on the shapes is used.
    pub depth_gate_m: f64,
}

impl Default for ProjectiveParams {
    /// Every second pixel (0.67 cm at 2 m with f = 600 px, below the §5 lateral noise),
    /// a 24-pixel search (16 cm at 2 m) and a 45 cm depth gate (3 σ of the §5 noise).
    fn default() -> Self {
        Self {
            downsample: 2,
            search_radius_px: 24,
            depth_gate_m: 0.45,
        }
    }
}

impl ProjectiveParams {
    /// [`Error::InvalidParameter`] for a zero `downsample` or a NaN or negative gate.
    pub fn check(&self) -> Result<()> {
        if self.downsample == 0 {
            return Err(Error::InvalidParameter {
                name: "downsample",
                value: 0.0,
                reason: "must be at least 1",
            });
        }
        if !(self.depth_gate_m >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "depth_gate_m",
                value: self.depth_gate_m,
                reason: "must be non-negative (infinite: no gate)",
            });
        }
        Ok(())
    }
}

/// Per-thread scratch of [`ProjectiveAssociation::correspondences`].
#[derive(Debug, Clone)]
pub struct ProjectiveScratch {
    renderer: Renderer,
    buffers: ViewBuffers,
    /// Per rendered pixel: the nearest body pixel, or `u32::MAX`.
    nearest: Vec<u32>,
    /// Per rendered pixel: its wavefront distance (pixels).
    distance: Vec<u32>,
    queue: VecDeque<u32>,
}

/// Projective association for one sensor (module docs).
#[derive(Debug, Clone)]
pub struct ProjectiveAssociation {
    params: ProjectiveParams,
    camera: Camera,
    scene: Scene,
}

impl ProjectiveAssociation {
    /// The association for `model` seen by `camera` (the sensor's, full resolution; a
    /// pinhole without distortion).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for bad settings or a camera with lens distortion;
    /// model or camera errors.
    pub fn new(model: &Model, camera: &Camera, params: ProjectiveParams) -> Result<Self> {
        params.check()?;
        Ok(Self {
            params,
            camera: coarse_camera(camera, params.downsample)?,
            scene: Scene::new(model.clone())?,
        })
    }

    /// The settings.
    pub fn params(&self) -> &ProjectiveParams {
        &self.params
    }

    /// The body model.
    pub fn model(&self) -> &Model {
        self.scene.model()
    }

    /// The camera the hypotheses are rendered into.
    pub fn render_camera(&self) -> &Camera {
        &self.camera
    }

    /// Scratch (one per thread).
    pub fn scratch(&self) -> ProjectiveScratch {
        ProjectiveScratch {
            renderer: Renderer::new(&self.scene),
            buffers: ViewBuffers::new(),
            nearest: Vec::new(),
            distance: Vec::new(),
            queue: VecDeque::new(),
        }
    }

    /// Correspondences of `points` (world frame) to `body` posed in `ws` (module docs)
    /// into `out` (cleared first).
    ///
    /// # Errors
    /// Renderer errors (a workspace of another model, non-finite poses).
    pub fn correspondences(
        &self,
        body: &ArticulatedBody,
        ws: &BodyWorkspace,
        points: &[Point3<f64>],
        scratch: &mut ProjectiveScratch,
        out: &mut Vec<Correspondence>,
    ) -> Result<()> {
        out.clear();
        let s = scratch;
        s.renderer
            .render(&self.scene, ws.state(), &self.camera, &mut s.buffers)?;
        let (w, h) = (s.buffers.width(), s.buffers.height());
        let n = w * h;
        s.nearest.clear();
        s.nearest.resize(n, u32::MAX);
        s.distance.clear();
        s.distance.resize(n, u32::MAX);
        s.queue.clear();
        for (i, &label) in s.buffers.label().iter().enumerate() {
            if label == LABEL_BODY {
                s.nearest[i] = i as u32;
                s.distance[i] = 0;
                s.queue.push_back(i as u32);
            }
        }
        // Multi-source wavefront over the background, 8 neighbours.
        let radius = self.params.search_radius_px;
        while let Some(i) = s.queue.pop_front() {
            let i = i as usize;
            let d = s.distance[i];
            if d >= radius {
                continue;
            }
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            for (dx, dy) in [
                (-1, -1),
                (0, -1),
                (1, -1),
                (-1, 0),
                (1, 0),
                (-1, 1),
                (0, 1),
                (1, 1),
            ] {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w as i64 || ny >= h as i64 {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if s.distance[j] == u32::MAX {
                    s.distance[j] = d + 1;
                    s.nearest[j] = s.nearest[i];
                    s.queue.push_back(j as u32);
                }
            }
        }
        let (part, point, depth) = (s.buffers.part(), s.buffers.point(), s.buffers.depth_m());
        let gate = self.params.depth_gate_m;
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
            let Some(&j) = s.nearest.get(v * w + u) else {
                continue;
            };
            let j = j as usize;
            let (Some(&link), Some(hit), Some(&z)) = (part.get(j), point.get(j), depth.get(j))
            else {
                continue;
            };
            let (link, hit) = if (z - c.z).abs() <= gate {
                (link as usize, *hit)
            } else {
                // A hidden surface: the closest point on the shapes.
                let Some(sp) = body.shapes().closest_point(ws.shape_poses(), p) else {
                    continue;
                };
                (sp.link, sp.point)
            };
            let Some(pose) = ws.state().link_pose(link) else {
                continue;
            };
            out.push(Correspondence {
                link,
                local: pose.inverse_transform_point(&hit),
                observed: *p,
            });
        }
        Ok(())
    }
}
