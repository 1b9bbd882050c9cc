//! Rendering of the hand (and occluding objects) into a calibrated camera or stereo
//! rig, and extraction of the hand's outer contour with ground truth: the rendering
//! half of the synthetic stereo hand-sequence generator.
//!
//! # Scene and rendering
//!
//! The ray-casting renderer is `robot_model::render`, re-exported here: a [`Scene`]
//! is the hand model — `datasets/models/human_hand.urdf` — with its collision shapes
//! placed by a kinematic state, plus rigid [`SceneObject`]s (the cup or box being
//! manipulated, the sleeve) that can occlude it. [`Renderer::render`] fills a reusable
//! [`ViewBuffers`] with, per pixel, a label ([`LABEL_BACKGROUND`], [`LABEL_HAND`] — the
//! renderer's [`LABEL_BODY`] — or [`LABEL_OBJECT`]), the depth of the first hit, its
//! world point, its hand link or object ([`ViewBuffers::part`]), shape and normal. See
//! `robot_model::render` for the conventions, the culling and the determinism
//! (bit-identical for any thread count).
//!
//! # Contours
//!
//! [`ContourTracer::hand_contour`] takes the hand silhouette of a rendered view (pixels
//! whose first hit is the hand; an object in front removes them), keeps its largest
//! 8-connected component (the first one in raster order on ties) and follows its outer
//! border with the border-following step of Suzuki & Abe (1985, "Topological
//! structural analysis of digitized binary images by border following", CVGIP 30,
//! 32-46) for an outer border, started at the component's first pixel in raster order.
//! Holes are ignored. The result, [`Contour2d`], lists the border pixels' centres in
//! order, **counter-clockwise as the image is displayed** (x right, y down): walking
//! along the contour, the hand lies to the left on screen, and the shoelace sum
//! `½ Σ (xᵢ yᵢ₊₁ − xᵢ₊₁ yᵢ)` over the raw pixel coordinates is **negative**.
//! Consecutive points (and the last and the first) are 8-neighbours; a pixel is listed
//! again where the border passes it twice (one-pixel-wide parts). Pixels outside the
//! image count as background, so a hand cut by the image border is traced along it.
//!
//! The tracer owns its scratch (component labels, flood-fill stack), sized on first
//! use and reused after that, so one tracer serves any number of views and frames
//! without allocating beyond the contour itself. Component ids are reset only inside
//! the view's rendered rectangle; every pixel is also checked against the view's
//! current label, so ids left elsewhere by an earlier trace are never followed.

use crate::error::{Error, Result};
use nalgebra::{Point2, Point3};
pub use robot_model::render::{
    ObjectShape, PixelRect, Renderer, Scene, SceneObject, ViewBuffers, LABEL_BACKGROUND,
    LABEL_BODY, LABEL_OBJECT, NEAR_M, NO_PART, NO_SHAPE,
};

/// Label of a pixel whose first hit is the hand: the renderer's [`LABEL_BODY`].
pub const LABEL_HAND: u8 = LABEL_BODY;

/// The hand-contour tracer and its reusable scratch (see the module documentation).
#[derive(Debug, Clone, Default)]
pub struct ContourTracer {
    /// Connected-component labels (0 = unvisited).
    component: Vec<u32>,
    /// Flood-fill stack.
    stack: Vec<usize>,
}

impl ContourTracer {
    /// A tracer with empty scratch; the first trace sizes it to its view.
    pub fn new() -> ContourTracer {
        ContourTracer::default()
    }

    /// The outer contour of the largest 8-connected component of the hand silhouette
    /// in `view` (see the module documentation for the algorithm and the
    /// orientation), each point with its ground-truth world point and hand link.
    ///
    /// Errors with [`Error::Empty`] when no pixel sees the hand.
    pub fn hand_contour(&mut self, view: &ViewBuffers) -> Result<Contour2d> {
        let empty = || Error::Empty {
            what: "hand silhouette",
        };
        let rect = view.rendered_rect().ok_or_else(empty)?;
        let (w, h) = (view.width(), view.height());
        let label = view.label();
        if self.component.len() != label.len() {
            self.component = vec![0; label.len()];
        } else {
            for y in rect.y0..=rect.y1 {
                if let Some(s) = self.component.get_mut(y * w + rect.x0..=y * w + rect.x1) {
                    s.fill(0);
                }
            }
        }
        // Label the components in raster order; keep the largest (first on ties) and
        // its first pixel, which is its topmost-leftmost one.
        let mut next = 0u32;
        let mut best: Option<(u32, usize, usize)> = None; // (id, size, seed)
        for y in rect.y0..=rect.y1 {
            for x in rect.x0..=rect.x1 {
                let i = y * w + x;
                if label.get(i) != Some(&LABEL_HAND) || self.component.get(i) != Some(&0) {
                    continue;
                }
                next = next.checked_add(1).ok_or(Error::Degenerate {
                    what: "hand silhouette",
                    reason: "more connected components than u32 can count",
                    value: f64::from(u32::MAX),
                })?;
                let size = self.flood(label, w, h, i, next);
                if best.is_none_or(|(_, s, _)| size > s) {
                    best = Some((next, size, i));
                }
            }
        }
        let (id, size, seed) = best.ok_or_else(empty)?;
        let fg = |x: i64, y: i64| -> bool {
            x >= 0
                && y >= 0
                && (x as usize) < w
                && (y as usize) < h
                // Component ids are reset only inside the current rectangle; the pixel
                // label (reset wherever the previous frame drew) rules out stale ids.
                && label.get(y as usize * w + x as usize) == Some(&LABEL_HAND)
                && self.component.get(y as usize * w + x as usize) == Some(&id)
        };
        let start = ((seed % w) as i64, (seed / w) as i64);
        let pixels = trace_outer_border(start, size, fg)?;
        let mut contour = Contour2d {
            points: Vec::with_capacity(pixels.len()),
            world: Vec::with_capacity(pixels.len()),
            link: Vec::with_capacity(pixels.len()),
        };
        for (x, y) in pixels {
            let i = y as usize * w + x as usize;
            let (Some(p), Some(&part)) = (view.point().get(i), view.part().get(i)) else {
                return Err(Error::DimensionMismatch {
                    what: "render buffers",
                    expected: w * h,
                    got: i,
                });
            };
            contour.points.push(Point2::new(x as f64, y as f64));
            contour.world.push(*p);
            contour.link.push(part as usize);
        }
        Ok(contour)
    }

    /// Flood-fills the hand pixels (of the `w × h` image `label`) 8-connected to
    /// `seed` with `id`; returns the count.
    fn flood(&mut self, label: &[u8], w: usize, h: usize, seed: usize, id: u32) -> usize {
        self.stack.clear();
        self.stack.push(seed);
        if let Some(c) = self.component.get_mut(seed) {
            *c = id;
        }
        let mut size = 0;
        while let Some(i) = self.stack.pop() {
            size += 1;
            let (x, y) = (i % w, i / w);
            for (dx, dy) in NEIGHBOURS {
                let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                if nx < 0 || ny < 0 || nx as usize >= w || ny as usize >= h {
                    continue;
                }
                let j = ny as usize * w + nx as usize;
                if label.get(j) == Some(&LABEL_HAND) {
                    if let Some(c) = self.component.get_mut(j) {
                        if *c == 0 {
                            *c = id;
                            self.stack.push(j);
                        }
                    }
                }
            }
        }
        size
    }
}

/// The eight neighbours in counter-clockwise order as displayed (y down), starting
/// east: E, NE, N, NW, W, SW, S, SE.
const NEIGHBOURS: [(i64, i64); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Index into [`NEIGHBOURS`] of the step from `a` to its 8-neighbour `b`.
fn direction(a: (i64, i64), b: (i64, i64)) -> usize {
    NEIGHBOURS
        .iter()
        .position(|&d| d == (b.0 - a.0, b.1 - a.1))
        .unwrap_or(0)
}

/// Suzuki-Abe border following of the outer border through `start`, the
/// topmost-leftmost pixel of a component of `size` pixels (so its west neighbour is
/// background), counter-clockwise as displayed.
fn trace_outer_border(
    start: (i64, i64),
    size: usize,
    fg: impl Fn(i64, i64) -> bool,
) -> Result<Vec<(i64, i64)>> {
    let at = |p: (i64, i64), k: usize| {
        let (dx, dy) = NEIGHBOURS[k % 8];
        (p.0 + dx, p.1 + dy)
    };
    // (3.1) Clockwise from the west neighbour: the first foreground pixel is the
    // border's last pixel before it returns to the start.
    let Some(first) = (0..8)
        .map(|i| at(start, (4 + 8 - i) % 8))
        .find(|&p| fg(p.0, p.1))
    else {
        return Ok(vec![start]); // an isolated pixel
    };
    let mut out = Vec::new();
    let (mut previous, mut current) = (first, start);
    // Each pixel is entered at most four times by a border (once per side), so a
    // longer walk means the invariants are broken: fail instead of looping.
    let max_steps = 4 * size + 8;
    loop {
        // (3.3) Counter-clockwise around `current`, starting after `previous`.
        let from = direction(current, previous);
        let next = (1..=8)
            .map(|i| at(current, from + i))
            .find(|&p| fg(p.0, p.1))
            .unwrap_or(previous);
        out.push(current);
        // (3.5) Back at the start, about to repeat the first step: done.
        if next == start && current == first {
            break;
        }
        if out.len() > max_steps {
            return Err(Error::Degenerate {
                what: "hand contour",
                reason: "border following did not close",
                value: out.len() as f64,
            });
        }
        previous = current;
        current = next;
    }
    Ok(out)
}

/// A closed outer contour of the hand silhouette in one view, with ground truth (see
/// the module documentation for the order and orientation).
#[derive(Debug, Clone, PartialEq)]
pub struct Contour2d {
    /// Border pixels' centres (observed pixels: x right, y down), in order,
    /// counter-clockwise as displayed; consecutive points and the last and first are
    /// 8-neighbours.
    pub points: Vec<Point2<f64>>,
    /// The world point (m) the camera sees at each border pixel: the first hit of its
    /// ray, on the hand's surface.
    pub world: Vec<Point3<f64>>,
    /// The hand link (index into `Model::links`) of each border pixel's hit, to tell
    /// e.g. fingertip regions (links `<finger>_distal`).
    pub link: Vec<usize>,
}
