//! Synthetic stereo images of a person for paper 04 (Azad et al. 2007, §V): the
//! upper-body model in a solid-coloured shirt with skin-coloured head and hands, in
//! front of a cluttered room, seen by a calibrated stereo head with an 11 cm baseline
//! at 320 × 240 and 25 Hz, with shading and sensor noise.
//!
//! **Rendering.** Each view is ray cast with `robot_model::render` (analytic hits on the
//! model's shapes and the room's boxes; per pixel the first hit, its link or object and
//! its surface normal). A pixel's colour is its material's albedo times Lambertian
//! shading `ambient + diffuse · max(0, n · l)` with one distant light, plus Gaussian
//! sensor noise per channel, rounded to 8 bits.
//!
//! **Materials.** The shirt (torso, shoulder girdle, upper arms and forearms: long
//! sleeves) is one solid colour; skin (neck, head, hands) another, both varied per
//! person. The room is a back wall tiled with coloured patches and some boxes
//! (furniture) between the wall and the person, all in colours outside the pipeline's
//! skin and shirt intervals — except the optional **skin-coloured distractors** (boxes
//! of a skin-like hue, e.g. cardboard or wood), which test the blob matching. An
//! optional **table** stands between the person and the cameras.
//!
//! The room is drawn per sequence from the seed and stays fixed; every frame's noise is
//! drawn from `(seed, frame, view, row)`, so the images do not depend on the thread
//! count. Parameters and their sources are in `docs/azad2007-stereo-sequences.md`.

use crate::error::{Error, Result};
use crate::image::RgbImage;
use crate::model::UpperBody;
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use oac_core::rng::item_rng;
use oac_core::{Camera, Intrinsics, StereoRig};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use robot_model::render::{
    ObjectShape, Renderer, Scene, SceneObject, ViewBuffers, LABEL_BODY, LABEL_OBJECT,
};
use robot_model::State;
use serde::{Deserialize, Serialize};

/// The stereo head and the image formation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimParams {
    /// Image width (px). Paper: 320.
    pub width: u32,
    /// Image height (px). Paper: 240.
    pub height: u32,
    /// Frame rate (Hz). Paper: 25.
    pub rate_hz: f64,
    /// Focal length (px).
    pub focal_px: f64,
    /// Baseline (m). Paper: "approximately eleven centimeters".
    pub baseline_m: f64,
    /// Height of the cameras above the floor (m).
    pub camera_height_m: f64,
    /// Downward tilt of both (parallel) optical axes (rad).
    pub tilt_rad: f64,
    /// Sensor noise, standard deviation per channel (8-bit levels).
    pub noise_dn: f64,
    /// Ambient share of the shading.
    pub ambient: f64,
    /// Direction *towards* the light (world frame, normalised on use).
    pub light_towards: [f64; 3],
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            width: 320,
            height: 240,
            rate_hz: 25.0,
            focal_px: 270.0,
            baseline_m: 0.11,
            camera_height_m: 1.5,
            tilt_rad: 8f64.to_radians(),
            noise_dn: 2.0,
            ambient: 0.45,
            light_towards: [-0.5, 0.3, 0.8],
        }
    }
}

impl SimParams {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first bad one.
    pub fn check(&self) -> Result<()> {
        if self.width == 0 || self.height == 0 {
            return Err(Error::Degenerate {
                what: "image size",
                reason: "zero width or height",
            });
        }
        for (name, v) in [
            ("rate_hz", self.rate_hz),
            ("focal_px", self.focal_px),
            ("baseline_m", self.baseline_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite and positive",
                });
            }
        }
        for (name, v) in [
            ("camera_height_m", self.camera_height_m),
            ("tilt_rad", self.tilt_rad),
            ("noise_dn", self.noise_dn),
        ] {
            if !v.is_finite() || (name == "noise_dn" && v < 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value: v,
                    reason: "must be finite (noise non-negative)",
                });
            }
        }
        if !(0.0..=1.0).contains(&self.ambient) {
            return Err(Error::InvalidParameter {
                name: "ambient",
                value: self.ambient,
                reason: "must lie in [0, 1]",
            });
        }
        let l = Vector3::from(self.light_towards);
        if !(l.iter().all(|v| v.is_finite()) && l.norm() > 1e-9) {
            return Err(Error::Degenerate {
                what: "light direction",
                reason: "must be finite and non-zero",
            });
        }
        Ok(())
    }

    /// The stereo head: two parallel cameras at `(0, ±b/2, camera_height_m)` looking
    /// along the world +x, tilted down by `tilt_rad`; the left camera is at `+y`.
    ///
    /// # Errors
    /// Invalid settings.
    pub fn rig(&self) -> Result<StereoRig> {
        self.check()?;
        let k = Intrinsics::new(
            self.focal_px,
            self.focal_px,
            0.5 * (f64::from(self.width) - 1.0),
            0.5 * (f64::from(self.height) - 1.0),
        )?;
        // Camera axes in the world: x right = −y_w, y down = −z_w, z forward = +x_w,
        // then the tilt about the camera x axis.
        let level = Rotation3::from_matrix_unchecked(Matrix3::new(
            0.0, 0.0, 1.0, //
            -1.0, 0.0, 0.0, //
            0.0, -1.0, 0.0,
        ));
        let tilt = Rotation3::from_axis_angle(&Vector3::x_axis(), -self.tilt_rad);
        let rotation = UnitQuaternion::from_rotation_matrix(&(level * tilt));
        let camera = |y: f64| -> Result<Camera> {
            Ok(Camera::new(
                k,
                self.width,
                self.height,
                Isometry3::from_parts(Translation3::new(0.0, y, self.camera_height_m), rotation),
            )?)
        };
        Ok(StereoRig::new(
            camera(0.5 * self.baseline_m)?,
            camera(-0.5 * self.baseline_m)?,
        )?)
    }
}

/// Colours of a person and a room.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Appearance {
    /// Shirt albedo (RGB, 0–255 at full light).
    pub shirt: [f64; 3],
    /// Skin albedo.
    pub skin: [f64; 3],
}

/// What is in the room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoomParams {
    /// Distance of the back wall from the cameras (m).
    pub wall_distance_m: f64,
    /// Number of furniture boxes.
    pub clutter: usize,
    /// Number of skin-coloured distractor boxes.
    pub skin_distractors: usize,
    /// A table between the person and the cameras: its near edge's distance from the
    /// cameras (m), or `None`.
    pub table_at_m: Option<f64>,
}

/// Material of a rendered pixel.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Material {
    Shirt,
    Skin,
    /// A room object with its albedo.
    Solid([f64; 3]),
    /// The back wall: tiles of `tile_m` coloured by a hash of the tile.
    Wall,
}

/// The scene of one sequence: model, room and colours (module docs).
#[derive(Debug, Clone)]
pub struct Simulator {
    params: SimParams,
    rig: StereoRig,
    scene: Scene,
    renderer: Renderer,
    state: State,
    buffers: [ViewBuffers; 2],
    link_material: Vec<Material>,
    object_material: Vec<Material>,
    appearance: Appearance,
    wall_seed: u64,
    light: Vector3<f64>,
    seed: u64,
}

/// Wall tile size (m).
const TILE_M: f64 = 0.25;

impl Simulator {
    /// A simulator for `body` with colours and a room drawn from `seed`.
    ///
    /// # Errors
    /// Invalid settings; rendering errors.
    pub fn new(body: &UpperBody, params: SimParams, room: RoomParams, seed: u64) -> Result<Self> {
        params.check()?;
        let rig = params.rig()?;
        let mut rng = item_rng(seed, 0);
        let mut scene = Scene::new(body.model().clone())?;
        let link_material = body
            .model()
            .links()
            .iter()
            .map(|l| {
                let n = l.name.as_str();
                if n == "head" || n.ends_with("_hand") {
                    Material::Skin
                } else {
                    Material::Shirt
                }
            })
            .collect();
        // Person-to-person colour variation (within the pipeline's intervals).
        let jitter = |rng: &mut rand_chacha::ChaCha8Rng, c: [f64; 3], d: f64| {
            let s = 1.0 + d * (2.0 * rng.random::<f64>() - 1.0);
            c.map(|v| (v * s).clamp(0.0, 255.0))
        };
        let appearance = Appearance {
            shirt: jitter(&mut rng, [40.0, 60.0, 205.0], 0.1),
            skin: jitter(&mut rng, [224.0, 172.0, 140.0], 0.08),
        };
        let mut object_material = Vec::new();
        // Back wall: a thick slab across the whole view.
        let wall_x = room.wall_distance_m;
        scene.add_object(SceneObject::new(
            ObjectShape::Box {
                size: Vector3::new(0.2, 12.0, 6.0),
            },
            Isometry3::translation(wall_x + 0.1, 0.0, 2.0),
        )?);
        object_material.push(Material::Wall);
        // Furniture: boxes near the wall, off the person's middle.
        for k in 0..room.clutter {
            let side = if k % 2 == 0 { 1.0 } else { -1.0 };
            let (w, d, h) = (
                uniform(&mut rng, 0.3, 0.8),
                uniform(&mut rng, 0.3, 0.6),
                uniform(&mut rng, 0.4, 1.8),
            );
            let y = side * uniform(&mut rng, 0.6, 1.8);
            let x = wall_x - uniform(&mut rng, 0.3, 1.0);
            scene.add_object(SceneObject::new(
                ObjectShape::Box {
                    size: Vector3::new(d, w, h),
                },
                Isometry3::translation(x, y, 0.5 * h),
            )?);
            object_material.push(Material::Solid(room_colour(&mut rng)));
        }
        for k in 0..room.skin_distractors {
            let side = if k % 2 == 0 { -1.0 } else { 1.0 };
            let s = uniform(&mut rng, 0.12, 0.25);
            let y = side * uniform(&mut rng, 0.5, 1.2);
            let z = uniform(&mut rng, 0.9, 1.7);
            let x = wall_x - uniform(&mut rng, 0.05, 0.6);
            scene.add_object(SceneObject::new(
                ObjectShape::Box {
                    size: Vector3::new(s, s, s),
                },
                Isometry3::translation(x, y, z),
            )?);
            object_material.push(Material::Solid(jitter(
                &mut rng,
                [214.0, 160.0, 118.0],
                0.05,
            )));
        }
        if let Some(near) = room.table_at_m {
            let (depth, width, height) = (0.7, 1.2, 0.74);
            scene.add_object(SceneObject::new(
                ObjectShape::Box {
                    size: Vector3::new(depth, width, 0.04),
                },
                Isometry3::translation(near + 0.5 * depth, 0.0, height - 0.02),
            )?);
            object_material.push(Material::Solid([150.0, 150.0, 150.0]));
        }
        let renderer = Renderer::new(&scene);
        let state = scene.new_state();
        Ok(Self {
            light: Vector3::from(params.light_towards).normalize(),
            wall_seed: rng.random(),
            params,
            rig,
            renderer,
            state,
            buffers: [ViewBuffers::with_normals(), ViewBuffers::with_normals()],
            link_material,
            object_material,
            appearance,
            scene,
            seed,
        })
    }

    /// The stereo head.
    pub fn rig(&self) -> &StereoRig {
        &self.rig
    }

    /// The settings.
    pub fn params(&self) -> &SimParams {
        &self.params
    }

    /// The person's colours.
    pub fn appearance(&self) -> &Appearance {
        &self.appearance
    }

    /// The render buffers of the last frame (left, right): labels, parts, depths.
    pub fn buffers(&self) -> &[ViewBuffers; 2] {
        &self.buffers
    }

    /// Renders configuration `q` as frame `frame` into `left` and `right` (resized to
    /// the cameras).
    ///
    /// # Errors
    /// Model errors for a bad configuration; rendering errors.
    pub fn render(
        &mut self,
        q: &[f64],
        frame: u64,
        left: &mut RgbImage,
        right: &mut RgbImage,
    ) -> Result<()> {
        self.scene.model().forward(q, &mut self.state)?;
        let [bl, br] = &mut self.buffers;
        self.renderer
            .render_stereo(&self.scene, &self.state, &self.rig, bl, br)?;
        for (view, (buf, out)) in [(&self.buffers[0], left), (&self.buffers[1], right)]
            .into_iter()
            .enumerate()
        {
            self.shade(buf, frame, view as u64, out)?;
        }
        Ok(())
    }

    fn shade(&self, buf: &ViewBuffers, frame: u64, view: u64, out: &mut RgbImage) -> Result<()> {
        let (w, h) = (self.params.width as usize, self.params.height as usize);
        out.resize_to(w, h)?;
        let (labels, parts, normals, points) = (buf.label(), buf.part(), buf.normal(), buf.point());
        let seed = self.seed;
        let noise = self.params.noise_dn;
        let (ambient, light) = (self.params.ambient, self.light);
        out.as_mut_slice()
            .par_chunks_mut(3 * w)
            .enumerate()
            .for_each(|(y, row)| {
                let mut rng = item_rng(seed ^ 0x5EED, (frame * 2 + view) * h as u64 + y as u64);
                // The last wall tile's colour: neighbouring pixels mostly share a tile,
                // and each tile's colour costs a generator's set-up.
                let mut tile: Option<((i64, i64), [f64; 3])> = None;
                for (x, px) in row.chunks_exact_mut(3).enumerate() {
                    let i = y * w + x;
                    let material = match labels.get(i).copied() {
                        Some(LABEL_BODY) => parts
                            .get(i)
                            .and_then(|&p| self.link_material.get(p as usize))
                            .copied(),
                        Some(LABEL_OBJECT) => parts
                            .get(i)
                            .and_then(|&p| self.object_material.get(p as usize))
                            .copied(),
                        _ => None,
                    };
                    let albedo = match material {
                        Some(Material::Shirt) => self.appearance.shirt,
                        Some(Material::Skin) => self.appearance.skin,
                        Some(Material::Solid(c)) => c,
                        Some(Material::Wall) => points.get(i).map_or([128.0; 3], |p| {
                            let t = wall_tile(p);
                            match tile {
                                Some((last, c)) if last == t => c,
                                _ => {
                                    let c = tile_colour(self.wall_seed, t);
                                    tile = Some((t, c));
                                    c
                                }
                            }
                        }),
                        None => [128.0; 3],
                    };
                    let shading = normals.get(i).map_or(1.0, |n| {
                        if n.x.is_finite() {
                            ambient + (1.0 - ambient) * n.dot(&light).max(0.0)
                        } else {
                            1.0
                        }
                    });
                    for (c, &a) in px.iter_mut().zip(&albedo) {
                        let z: f64 = if noise > 0.0 {
                            StandardNormal.sample(&mut rng)
                        } else {
                            0.0
                        };
                        *c = (a * shading + noise * z).round().clamp(0.0, 255.0) as u8;
                    }
                }
            });
        Ok(())
    }
}

fn uniform<R: Rng + ?Sized>(rng: &mut R, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// A room colour outside the skin (hue 0–25°·2 with enough saturation) and shirt
/// (blue) intervals: greys, greens, yellows, purples and desaturated tones.
fn room_colour<R: Rng + ?Sized>(rng: &mut R) -> [f64; 3] {
    const PALETTE: [[f64; 3]; 8] = [
        [120.0, 120.0, 120.0],
        [80.0, 140.0, 70.0],
        [200.0, 200.0, 90.0],
        [150.0, 90.0, 160.0],
        [60.0, 60.0, 60.0],
        [190.0, 190.0, 180.0],
        [70.0, 150.0, 150.0],
        [140.0, 70.0, 100.0],
    ];
    let c = PALETTE[(rng.random::<u64>() % PALETTE.len() as u64) as usize];
    let s = 0.85 + 0.3 * rng.random::<f64>();
    c.map(|v| (v * s).clamp(0.0, 255.0))
}

/// The back wall's tile (of [`TILE_M`]) at a world point.
fn wall_tile(p: &Point3<f64>) -> (i64, i64) {
    ((p.y / TILE_M).floor() as i64, (p.z / TILE_M).floor() as i64)
}

/// The back wall's colour in tile `(ty, tz)` ([`wall_tile`]): a colour of the room
/// palette chosen by a hash of the tile and the wall's seed.
fn tile_colour(seed: u64, (ty, tz): (i64, i64)) -> [f64; 3] {
    let h = oac_core::rng::item_seed(seed, (ty.wrapping_mul(1_000_003) ^ tz) as u64);
    let mut rng = item_rng(h, 0);
    room_colour(&mut rng)
}
