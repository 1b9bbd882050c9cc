//! Overlays of an estimate on an input image, as in Fig. 5 of paper 04 (Azad et al.
//! 2007: "input images of the left camera with projected estimation") and Fig. 4 (the
//! automatic initialisation).
//!
//! [`draw_estimate`] poses the [`UpperBody`] in a configuration, samples its silhouette
//! edges densely in a [`CameraView`] ([`UpperBody::project_edges`], the outlines the edge
//! cue reads) and colours those pixels, with a cross at each projected entity
//! `f_1, f_2, f_3` (left hand, right hand, head; [`UpperBody::entities`]).
//! [`draw_world_point`] marks a 3-D point, e.g. a triangulated blob position `c_i`, and
//! [`draw_cross`] a pixel position.
//!
//! Pixel `(x, y)` is the pixel whose centre is at `(x, y)` (the workspace's camera
//! convention), so a sample at sub-pixel position `p` colours the pixel
//! `(round(p.x), round(p.y))`. Everything outside the image is clipped silently.

use crate::error::{Error, Result};
use crate::image::RgbImage;
use crate::model::{CameraView, ModelWorkspace, UpperBody};
use nalgebra::{Point2, Point3};

/// Spacing (px) of the edge samples [`draw_estimate`] colours: below one pixel, so the
/// outlines are drawn as connected lines.
pub const OVERLAY_EDGE_SPACING_PX: f64 = 0.5;

/// Half length (px) of the crosses [`draw_estimate`] draws at the projected entities.
pub const ENTITY_CROSS_HALF_PX: usize = 4;

/// Colours pixel `(x, y)` if it lies inside the image (and `x, y` are finite); returns
/// whether it did.
fn put(image: &mut RgbImage, x: f64, y: f64, colour: [u8; 3]) -> bool {
    if !(x.is_finite() && y.is_finite()) {
        return false;
    }
    let (xr, yr) = (x.round(), y.round());
    if xr < 0.0 || yr < 0.0 || xr >= image.width() as f64 || yr >= image.height() as f64 {
        return false;
    }
    // In range of the image, hence of usize; `set` checks the bounds once more.
    image.set(xr as usize, yr as usize, colour).is_ok()
}

/// Draws an axis-aligned cross of half length `half_px` (pixels each side of the centre)
/// centred at pixel position `centre`; returns the number of pixels coloured (0 if the
/// cross lies outside the image or `centre` is not finite).
pub fn draw_cross(
    image: &mut RgbImage,
    centre: Point2<f64>,
    half_px: usize,
    colour: [u8; 3],
) -> usize {
    let mut n = usize::from(put(image, centre.x, centre.y, colour));
    for k in 1..=half_px {
        let d = k as f64;
        for (dx, dy) in [(d, 0.0), (-d, 0.0), (0.0, d), (0.0, -d)] {
            n += usize::from(put(image, centre.x + dx, centre.y + dy, colour));
        }
    }
    n
}

/// Checks that `image` is the size of `view`'s camera.
fn check_size(image: &RgbImage, view: &CameraView) -> Result<()> {
    if image.is_empty() {
        return Err(Error::Empty {
            what: "overlay image",
        });
    }
    let (w, h) = view.size();
    let expected = (w as usize, h as usize);
    if image.dimensions() != expected {
        return Err(Error::ImageSizeMismatch {
            what: "overlay image vs. camera",
            expected,
            got: image.dimensions(),
        });
    }
    Ok(())
}

/// Marks the world point `p_world` (e.g. a triangulated blob `c_i`) with a cross of half
/// length `half_px` at its projection in `view`; returns whether any pixel was coloured
/// (`false` for a point behind the camera, outside the image or not finite).
///
/// # Errors
/// [`Error::Empty`] for an empty image, [`Error::ImageSizeMismatch`] if the image is
/// not the size of `view`'s camera.
pub fn draw_world_point(
    image: &mut RgbImage,
    view: &CameraView,
    p_world: &Point3<f64>,
    half_px: usize,
    colour: [u8; 3],
) -> Result<bool> {
    check_size(image, view)?;
    if !p_world.coords.iter().all(|v| v.is_finite()) {
        return Ok(false);
    }
    Ok(view
        .project(p_world)
        .is_some_and(|px| draw_cross(image, px, half_px, colour) > 0))
}

/// Draws the model in configuration `q` into `image` as `view` sees it: its silhouette
/// edges (sampled every [`OVERLAY_EDGE_SPACING_PX`]) and a cross of half length
/// [`ENTITY_CROSS_HALF_PX`] at each of the projected hands and head, all in `colour`.
/// `ws` is scratch (any workspace of `body`); returns the number of edge samples that
/// fell inside the image.
///
/// # Errors
/// [`Error::Empty`] for an empty image, [`Error::ImageSizeMismatch`] if the image is
/// not the size of `view`'s camera, [`Error::Robot`] for a configuration of the wrong
/// length or with non-finite values.
pub fn draw_estimate(
    image: &mut RgbImage,
    body: &UpperBody,
    view: &CameraView,
    q: &[f64],
    ws: &mut ModelWorkspace,
    colour: [u8; 3],
) -> Result<usize> {
    check_size(image, view)?;
    body.pose(q, ws)?;
    body.project_edges(view, OVERLAY_EDGE_SPACING_PX, ws)?;
    let mut inside = 0;
    for p in ws.edges() {
        inside += usize::from(put(image, p.x, p.y, colour));
    }
    for p in body.entities(ws)? {
        if let Some(px) = view.project(&p) {
            draw_cross(image, px, ENTITY_CROSS_HALF_PX, colour);
        }
    }
    Ok(inside)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::motion::{scripted_motion, Placement, ScriptedMotion};
    use crate::sim::SimParams;

    /// The evaluation's left camera (320 × 240, looking along the world +x).
    fn view() -> CameraView {
        let rig = SimParams::default().rig().unwrap();
        CameraView::new(rig.left(), 0.1).unwrap()
    }

    /// The standing person of the evaluation's `init` sequence, 2.4 m in front of the
    /// cameras, facing them.
    fn standing(body: &UpperBody) -> Vec<f64> {
        let placement = Placement {
            pelvis: [2.4, 0.0, 0.93],
            yaw_rad: std::f64::consts::PI,
        };
        let mut rng = oac_core::rng::item_rng(1, 0);
        let qs =
            scripted_motion(body, ScriptedMotion::Stand, &placement, 1, 25.0, &mut rng).unwrap();
        qs.into_iter().next().unwrap()
    }

    #[test]
    fn drawing_a_pose_colours_the_model_and_not_a_far_corner() {
        let body = UpperBody::paper().unwrap();
        let view = view();
        let mut ws = body.new_workspace();
        let q = standing(&body);
        // Where the model is: the projected head.
        body.pose(&q, &mut ws).unwrap();
        let head = view.project(&body.entities(&ws).unwrap()[2]).unwrap();
        let (hx, hy) = (head.x.round() as usize, head.y.round() as usize);
        assert!(hx < 320 && hy < 240, "head projects to {head:?}");
        let mut img = RgbImage::zeros(320, 240).unwrap();
        let colour = [255, 230, 0];
        let n = draw_estimate(&mut img, &body, &view, &q, &mut ws, colour).unwrap();
        assert!(n > 100, "only {n} edge samples inside the image");
        // The cross at the head's centre.
        assert_eq!(img.get(hx, hy), Some(colour));
        let coloured = img
            .as_slice()
            .chunks_exact(3)
            .filter(|p| p[0] == 255)
            .count();
        assert!(coloured > 200, "{coloured} pixels coloured");
        // A corner far from the person is untouched.
        for (x, y) in [(0, 0), (319, 0), (0, 239), (319, 239)] {
            assert_eq!(img.get(x, y), Some([0, 0, 0]), "corner ({x}, {y})");
        }
    }

    #[test]
    fn wrong_input_is_an_error_not_a_panic() {
        let body = UpperBody::paper().unwrap();
        let view = view();
        let mut ws = body.new_workspace();
        let mut img = RgbImage::zeros(320, 240).unwrap();
        let short = vec![0.0; body.dof() - 1];
        assert!(matches!(
            draw_estimate(&mut img, &body, &view, &short, &mut ws, [255, 0, 0]),
            Err(Error::Robot(_))
        ));
        let mut nan = standing(&body);
        nan[0] = f64::NAN;
        assert!(draw_estimate(&mut img, &body, &view, &nan, &mut ws, [255, 0, 0]).is_err());
        let mut small = RgbImage::zeros(160, 120).unwrap();
        let q = standing(&body);
        assert!(matches!(
            draw_estimate(&mut small, &body, &view, &q, &mut ws, [255, 0, 0]),
            Err(Error::ImageSizeMismatch { .. })
        ));
        let mut empty = RgbImage::default();
        assert!(matches!(
            draw_world_point(&mut empty, &view, &Point3::origin(), 3, [1, 2, 3]),
            Err(Error::Empty { .. })
        ));
        assert!(img.as_slice().iter().all(|&v| v == 0), "failed calls drew");
    }

    #[test]
    fn crosses_and_points_clip_at_the_border() {
        let view = view();
        let mut img = RgbImage::zeros(320, 240).unwrap();
        // Fully inside: 4 arms of 3 px plus the centre.
        assert_eq!(
            draw_cross(&mut img, Point2::new(10.0, 10.0), 3, [9, 9, 9]),
            13
        );
        // At the corner: the centre and two arms of 3 px remain.
        assert_eq!(draw_cross(&mut img, Point2::new(0.0, 0.0), 3, [9, 9, 9]), 7);
        assert_eq!(
            draw_cross(&mut img, Point2::new(-50.0, 5.0), 3, [9, 9, 9]),
            0
        );
        assert_eq!(
            draw_cross(&mut img, Point2::new(f64::NAN, 5.0), 3, [9, 9, 9]),
            0
        );
        // A point in front of the camera: the cross is centred on its projection.
        let ahead = Point3::new(2.0, 0.1, 1.2);
        let px = view.project(&ahead).unwrap();
        assert!(draw_world_point(&mut img, &view, &ahead, 2, [7, 7, 7]).unwrap());
        let (x, y) = (px.x.round() as usize, px.y.round() as usize);
        assert_eq!(img.get(x, y), Some([7, 7, 7]));
        assert_eq!(img.get(x + 2, y), Some([7, 7, 7]));
        assert_eq!(img.get(x + 3, y), Some([0, 0, 0]));
        // Behind the camera: nothing.
        let behind = Point3::new(-1.0, 0.0, 1.5);
        assert!(!draw_world_point(&mut img, &view, &behind, 2, [7, 7, 7]).unwrap());
    }
}
