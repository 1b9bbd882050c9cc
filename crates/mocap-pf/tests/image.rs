#![allow(clippy::unwrap_used)]
//! Public-API tests of the per-image pipeline (`mocap_pf::image`, §IV / Fig. 3 of Azad et
//! al. 2007). Expected values are computed by hand in the comments.

use mocap_pf::image::{
    binary_gradient, gaussian_3x3, gradient_map, hsv_of_rgb, rgb_to_hsv, segment,
    segment_skin_and_foreground, FloatImage, GradientMapFilter, GradientMapParams, GrayImage,
    HsvImage, HsvInterval, Pipeline, PipelineParams, RgbImage, StageTimings,
};
use mocap_pf::Error;
use proptest::prelude::*;
use std::time::Duration;

// ----------------------------------------------------------------------------------------
// helpers
// ----------------------------------------------------------------------------------------

/// HSV of one pixel through the image function.
fn hsv(rgb: [u8; 3]) -> [u8; 3] {
    let img = RgbImage::new(1, 1, rgb.to_vec()).unwrap();
    let mut out = HsvImage::default();
    rgb_to_hsv(&img, &mut out).unwrap();
    out.pixel(0, 0).unwrap()
}

/// The mask of `interval` over a row of HSV pixels.
fn seg_row(pixels: &[[u8; 3]], interval: &HsvInterval) -> Vec<u8> {
    let img = HsvImage::new(pixels.len(), 1, pixels.concat()).unwrap();
    let mut out = GrayImage::default();
    segment(&img, interval, &mut out).unwrap();
    out.into_vec()
}

/// Coordinates of the non-zero pixels of a mask.
fn marked(img: &GrayImage) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    for y in 0..img.height() {
        for x in 0..img.width() {
            if img.get(x, y).unwrap() != 0 {
                v.push((x, y));
            }
        }
    }
    v
}

// ----------------------------------------------------------------------------------------
// image types and bad input
// ----------------------------------------------------------------------------------------

#[test]
fn image_constructors_and_accessors() {
    // 3×2 RGB, pixel (x, y) = [x, y, 10x + y].
    let img = RgbImage::from_fn(3, 2, |x, y| [x as u8, y as u8, (10 * x + y) as u8]).unwrap();
    assert_eq!(img.dimensions(), (3, 2));
    assert_eq!(img.as_slice().len(), 18);
    // Row-major, interleaved: pixel (2, 1) starts at sample (1 * 3 + 2) * 3 = 15.
    assert_eq!(&img.as_slice()[15..18], &[2, 1, 21]);
    assert_eq!(img.get(2, 1), Some([2, 1, 21]));
    assert_eq!(img.get(3, 0), None);
    assert_eq!(img.get(0, 2), None);
    assert_eq!(img.row(1).unwrap(), &[0, 1, 1, 1, 1, 11, 2, 1, 21]);
    assert!(img.row(2).is_none());
    let again = RgbImage::new(3, 2, img.as_slice().to_vec()).unwrap();
    assert_eq!(again, img);

    let mut g = GrayImage::zeros(4, 3).unwrap();
    g.set(3, 2, 7).unwrap();
    assert_eq!(g.as_slice()[11], 7);
    assert_eq!(g.count_nonzero(), 1);
    assert!(matches!(
        g.set(4, 0, 1),
        Err(Error::InvalidParameter { name: "x", .. })
    ));
    assert!(matches!(
        g.pixel(0, 3),
        Err(Error::InvalidParameter { name: "y", .. })
    ));

    // resize_to keeps the allocation when shrinking and is a no-op for the same size.
    let ptr = g.as_slice().as_ptr();
    g.resize_to(4, 3).unwrap();
    assert_eq!(g.get(3, 2), Some(7));
    g.resize_to(2, 2).unwrap();
    assert_eq!((g.dimensions(), g.as_slice().len()), ((2, 2), 4));
    assert_eq!(g.as_slice().as_ptr(), ptr);

    assert!(RgbImage::default().is_empty());
    assert_eq!(RgbImage::default().dimensions(), (0, 0));
}

#[test]
fn bad_images_are_errors() {
    assert!(matches!(
        RgbImage::new(0, 5, vec![]),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(GrayImage::zeros(3, 0), Err(Error::Empty { .. })));
    // 2×2 RGB needs 12 samples.
    assert!(matches!(
        RgbImage::new(2, 2, vec![0; 11]),
        Err(Error::DimensionMismatch {
            expected: 12,
            got: 11,
            ..
        })
    ));
    assert!(matches!(
        GrayImage::new(3, 2, vec![0; 7]),
        Err(Error::DimensionMismatch {
            expected: 6,
            got: 7,
            ..
        })
    ));
    assert!(matches!(
        RgbImage::zeros(usize::MAX, 2),
        Err(Error::InvalidParameter {
            name: "width * height",
            ..
        })
    ));
    assert!(matches!(
        FloatImage::new(2, 1, vec![0.0, f32::NAN]),
        Err(Error::NonFinite { index: 1, .. })
    ));
    assert!(matches!(
        FloatImage::zeros(1, 1).unwrap().set(0, 0, f32::INFINITY),
        Err(Error::NonFinite { .. })
    ));
    // An 8-bit hue is at most 179.
    assert!(matches!(
        HsvImage::new(1, 1, vec![180, 0, 0]),
        Err(Error::InvalidParameter { name: "hue", .. })
    ));
    assert!(HsvImage::new(1, 1, vec![179, 255, 255]).is_ok());
    assert!(matches!(
        GrayImage::zeros(2, 2).unwrap().resize_to(0, 3),
        Err(Error::Empty { .. })
    ));

    // Operations reject the empty placeholder as input.
    let empty_rgb = RgbImage::default();
    let empty_gray = GrayImage::default();
    assert!(matches!(
        gaussian_3x3(&empty_rgb, &mut RgbImage::default()),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        rgb_to_hsv(&empty_rgb, &mut HsvImage::default()),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        segment(
            &HsvImage::default(),
            &HsvInterval::skin(),
            &mut GrayImage::default()
        ),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        binary_gradient(&empty_gray, &mut GrayImage::default()),
        Err(Error::Empty { .. })
    ));
    assert!(matches!(
        gradient_map(
            &empty_gray,
            &mut FloatImage::default(),
            &GradientMapParams::default()
        ),
        Err(Error::Empty { .. })
    ));
    let mut p = Pipeline::new(PipelineParams::default()).unwrap();
    assert!(matches!(p.process(&empty_rgb), Err(Error::Empty { .. })));
}

#[test]
fn bad_parameters_are_errors() {
    let ok = HsvInterval::skin();
    let bad = |f: fn(&mut HsvInterval)| {
        let mut i = ok;
        f(&mut i);
        i
    };
    let cases: [(HsvInterval, &str); 4] = [
        (bad(|i| i.h_min = 180), "h_min"),
        (bad(|i| i.h_max = 200), "h_max"),
        (bad(|i| (i.s_min, i.s_max) = (100, 99)), "s_min"),
        (bad(|i| (i.v_min, i.v_max) = (1, 0)), "v_min"),
    ];
    let hsv_img = HsvImage::zeros(2, 2).unwrap();
    for (interval, name) in cases {
        assert!(
            matches!(interval.check(), Err(Error::InvalidParameter { name: n, .. }) if n == name),
            "{name}"
        );
        assert!(matches!(
            segment(&hsv_img, &interval, &mut GrayImage::default()),
            Err(Error::InvalidParameter { .. })
        ));
        let params = PipelineParams {
            foreground: interval,
            ..PipelineParams::default()
        };
        assert!(matches!(
            params.check(),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(matches!(
            segment_skin_and_foreground(
                &hsv_img,
                &params,
                &mut GrayImage::default(),
                &mut GrayImage::default()
            ),
            Err(Error::InvalidParameter { .. })
        ));
        assert!(Pipeline::new(params).is_err());
    }
    assert!(matches!(
        HsvInterval::new(0, 180, 0, 255, 0, 255),
        Err(Error::InvalidParameter { name: "h_max", .. })
    ));
    assert!(matches!(
        HsvInterval::shirt(180, 10),
        Err(Error::InvalidParameter { name: "hue", .. })
    ));
    assert!(matches!(
        HsvInterval::shirt(100, 90),
        Err(Error::InvalidParameter {
            name: "hue_tolerance",
            ..
        })
    ));

    let g = |sigma_px: f64, radius: usize| GradientMapParams { sigma_px, radius };
    assert!(g(1.5, 4).check().is_ok());
    assert!(matches!(
        g(0.0, 4).check(),
        Err(Error::InvalidParameter {
            name: "sigma_px",
            ..
        })
    ));
    assert!(matches!(
        g(-1.0, 4).check(),
        Err(Error::InvalidParameter {
            name: "sigma_px",
            ..
        })
    ));
    assert!(matches!(
        g(f64::NAN, 4).check(),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        g(f64::INFINITY, 4).check(),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        g(1.5, 0).check(),
        Err(Error::InvalidParameter { name: "radius", .. })
    ));
    assert!(matches!(
        g(1.5, 33).check(),
        Err(Error::InvalidParameter { name: "radius", .. })
    ));
    assert!(GradientMapFilter::new(g(0.0, 4)).is_err());
    let params = PipelineParams {
        gradient: g(1.5, 0),
        ..PipelineParams::default()
    };
    assert!(Pipeline::new(params).is_err());
}

// ----------------------------------------------------------------------------------------
// HSV
// ----------------------------------------------------------------------------------------

#[test]
fn hsv_of_primary_and_gray_colours() {
    // V = max, Δ = V − min, S = round(255 Δ / V), H = round(30 n / Δ) (+180 if < 0).
    let cases = [
        // red: V = R = 255, Δ = 255, n = G − B = 0 → H 0; S = 255.
        ([255, 0, 0], [0, 255, 255]),
        // green: V = G, n = B − R + 2Δ = 510 → H = 30·510/255 = 60 (120°).
        ([0, 255, 0], [60, 255, 255]),
        // blue: V = B, n = R − G + 4Δ = 1020 → H = 120 (240°).
        ([0, 0, 255], [120, 255, 255]),
        // yellow: V = R (R wins the tie), n = G − B = 255 → H = 30 (60°).
        ([255, 255, 0], [30, 255, 255]),
        // cyan: V = G, n = B − R + 2Δ = 765 → H = 90 (180°).
        ([0, 255, 255], [90, 255, 255]),
        // magenta: V = R, n = G − B = −255 → −30 + 180 = 150 (300°).
        ([255, 0, 255], [150, 255, 255]),
        // white, black, gray: Δ = 0 → H = S = 0, V = max.
        ([255, 255, 255], [0, 0, 255]),
        ([0, 0, 0], [0, 0, 0]),
        ([128, 128, 128], [0, 0, 128]),
        // skin (224, 172, 140): V = 224, Δ = 84, n = 172 − 140 = 32,
        // H = round(30·32/84 = 11.43) = 11, S = round(255·84/224 = 95.625) = 96.
        ([224, 172, 140], [11, 96, 224]),
        // (255, 0, 128): V = R, Δ = 255, n = −128, 30·(−128)/255 = −15.06 → −15 → 165.
        ([255, 0, 128], [165, 255, 255]),
        // round half up on exact ties: (60, 1, 0): Δ = 60, n = 1 → H = 0.5 → 1.
        ([60, 1, 0], [1, 255, 60]),
        // (2, 1, 1): S = 255·1/2 = 127.5 → 128.
        ([2, 1, 1], [0, 128, 2]),
        // (40, 60, 200): V = B, Δ = 160, n = 40 − 60 + 640 = 620,
        // H = 30·620/160 = 116.25 → 116; S = 255·160/200 = 204.
        ([40, 60, 200], [116, 204, 200]),
    ];
    for (rgb, expected) in cases {
        assert_eq!(hsv(rgb), expected, "RGB {rgb:?}");
        assert_eq!(hsv_of_rgb(rgb), expected, "RGB {rgb:?}");
    }
}

/// OpenCV's fixed-point `RGB2HSV_b` (hsv_shift = 12, reciprocal tables rounded with
/// cvRound = ties to even), re-implemented from its published algorithm as a reference.
fn opencv_hsv(rgb: [u8; 3]) -> [u8; 3] {
    let [r, g, b] = rgb.map(i32::from);
    let sdiv = |i: i32| {
        if i == 0 {
            0
        } else {
            (f64::from(255 << 12) / f64::from(i)).round_ties_even() as i32
        }
    };
    let hdiv = |i: i32| {
        if i == 0 {
            0
        } else {
            (f64::from(180 << 12) / (6.0 * f64::from(i))).round_ties_even() as i32
        }
    };
    let v = r.max(g).max(b);
    let diff = v - r.min(g).min(b);
    let s = (diff * sdiv(v) + (1 << 11)) >> 12;
    let n = if v == r {
        g - b
    } else if v == g {
        b - r + 2 * diff
    } else {
        r - g + 4 * diff
    };
    let mut h = (n * hdiv(diff) + (1 << 11)) >> 12;
    if h < 0 {
        h += 180;
    }
    [h as u8, s as u8, v as u8]
}

#[test]
fn hsv_of_every_colour_is_the_exact_rounded_formula() {
    // All 2^24 colours as one 4096×4096 image: pixel index = (r << 16) | (g << 8) | b.
    let n = 1usize << 24;
    let mut data = Vec::with_capacity(3 * n);
    for i in 0..n {
        data.extend_from_slice(&[(i >> 16) as u8, (i >> 8) as u8, i as u8]);
    }
    let img = RgbImage::new(4096, 4096, data).unwrap();
    let mut out = HsvImage::default();
    rgb_to_hsv(&img, &mut out).unwrap();
    let (mut differ_from_opencv, mut max_diff, mut h_differs) = (0usize, 0i32, 0usize);
    for (p, q) in img
        .as_slice()
        .chunks_exact(3)
        .zip(out.as_slice().chunks_exact(3))
    {
        let [r, g, b] = [p[0], p[1], p[2]].map(i64::from);
        // Integer reference of the documented formulas.
        let v = r.max(g).max(b);
        let d = v - r.min(g).min(b);
        let s = if v == 0 { 0 } else { (510 * d + v) / (2 * v) };
        let num = if v == r {
            g - b
        } else if v == g {
            b - r + 2 * d
        } else {
            r - g + 4 * d
        };
        let h = if d == 0 {
            0
        } else {
            ((60 * num + 361 * d) / (2 * d)) % 180
        };
        assert_eq!(
            [i64::from(q[0]), i64::from(q[1]), i64::from(q[2])],
            [h, s, v],
            "{p:?}"
        );
        assert!(q[0] <= 179);
        let cv = opencv_hsv([p[0], p[1], p[2]]);
        if cv != [q[0], q[1], q[2]] {
            differ_from_opencv += 1;
            h_differs += usize::from(cv[0] != q[0]);
            // Hue 179 vs 0 would be a wrap-around difference of 1 as well.
            let dh = (i32::from(cv[0]) - i32::from(q[0])).rem_euclid(180);
            let dh = dh.min(180 - dh);
            max_diff = max_diff
                .max(dh)
                .max((i32::from(cv[1]) - i32::from(q[1])).abs());
            assert_eq!(cv[2], q[2]);
        }
    }
    eprintln!(
        "HSV: {differ_from_opencv} of {n} colours differ from OpenCV's tables \
         ({h_differs} in H), by at most {max_diff}"
    );
    // The fixed-point tables disagree with exact rounding by 1 on a few percent of the
    // colours (measured: 398 486 = 2.4 %), never by more.
    assert_eq!(max_diff, 1, "max difference from OpenCV");
    assert!(differ_from_opencv < n / 25, "{differ_from_opencv}");
}

// ----------------------------------------------------------------------------------------
// segmentation
// ----------------------------------------------------------------------------------------

#[test]
fn segmentation_bounds_are_inclusive() {
    let iv = HsvInterval::new(20, 40, 50, 200, 30, 220).unwrap();
    assert!(!iv.wraps());
    let pixels = [
        [19, 100, 100],  // hue below
        [20, 100, 100],  // hue = h_min
        [40, 100, 100],  // hue = h_max
        [41, 100, 100],  // hue above
        [30, 49, 100],   // S below
        [30, 50, 100],   // S = s_min
        [30, 200, 100],  // S = s_max
        [30, 201, 100],  // S above
        [30, 100, 29],   // V below
        [30, 100, 30],   // V = v_min
        [30, 100, 220],  // V = v_max
        [30, 100, 221],  // V above
        [170, 100, 100], // far hue
    ];
    let expected = [0, 255, 255, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0];
    assert_eq!(seg_row(&pixels, &iv), expected);
    for (p, e) in pixels.iter().zip(expected) {
        assert_eq!(iv.contains(*p), e == 255);
    }
}

#[test]
fn segmentation_with_a_wrapping_hue_interval() {
    // [170, 179] ∪ [0, 10], any S and V.
    let iv = HsvInterval::new(170, 10, 0, 255, 0, 255).unwrap();
    assert!(iv.wraps());
    let hues = [169u8, 170, 179, 0, 10, 11, 90];
    let pixels: Vec<[u8; 3]> = hues.iter().map(|&h| [h, 100, 100]).collect();
    assert_eq!(seg_row(&pixels, &iv), [0, 255, 255, 255, 255, 0, 0]);
    // The S/V bounds still apply on a wrapping interval.
    let iv = HsvInterval::new(170, 10, 50, 255, 0, 255).unwrap();
    assert_eq!(seg_row(&[[175, 49, 100], [175, 50, 100]], &iv), [0, 255]);
}

#[test]
fn default_skin_and_shirt_intervals() {
    let skin = HsvInterval::skin();
    // Light skin (224, 172, 140) → (11, 96, 224); dark skin (141, 85, 36): V = 141, Δ = 105,
    // n = 49, H = round(30·49/105 = 14) = 14, S = round(255·105/141 = 189.9) = 190.
    assert_eq!(hsv([141, 85, 36]), [14, 190, 141]);
    for rgb in [[224, 172, 140], [141, 85, 36]] {
        assert!(skin.contains(hsv(rgb)), "{rgb:?}");
    }
    // Gray (S = 0), pure blue (H 120), saturated red (S = 255), near-black (V = 30).
    for rgb in [[128, 128, 128], [0, 0, 255], [255, 0, 0], [30, 20, 10]] {
        assert!(!skin.contains(hsv(rgb)), "{rgb:?}");
    }

    let blue = HsvInterval::shirt(120, 15).unwrap();
    assert_eq!(
        (blue.h_min, blue.h_max, blue.s_min, blue.v_min),
        (105, 135, 80, 40)
    );
    assert_eq!(PipelineParams::default().foreground, blue);
    assert!(blue.contains(hsv([0, 0, 255])));
    assert!(blue.contains(hsv([40, 60, 200]))); // (116, 204, 200)
    assert!(!blue.contains(hsv([224, 172, 140])));
    assert!(!blue.contains(hsv([128, 128, 128])));
    // A red shirt wraps: 5 ± 10 → [175, 179] ∪ [0, 15].
    let red = HsvInterval::shirt(5, 10).unwrap();
    assert_eq!((red.h_min, red.h_max), (175, 15));
    assert!(red.wraps());
    assert!(red.contains(hsv([255, 0, 0])));
    assert!(red.contains(hsv([255, 0, 40]))); // H = 180 − round(30·40/255 = 4.7) = 175
    assert!(!red.contains(hsv([255, 0, 60]))); // H = 180 − round(7.06) = 173
}

proptest! {
    /// A wrapping interval is the union of its two non-wrapping halves.
    #[test]
    fn wrapping_interval_is_a_union(
        h_min in 1u8..=179, h_max_frac in 0.0f64..1.0,
        s in 0u8..=255, v in 0u8..=255, h in 0u8..=179,
    ) {
        let h_max = ((f64::from(h_min) * h_max_frac) as u8).min(h_min - 1);
        let wrap = HsvInterval::new(h_min, h_max, 40, 200, 30, 220).unwrap();
        let upper = HsvInterval { h_max: 179, ..wrap };
        let lower = HsvInterval { h_min: 0, ..wrap };
        let p = [h, s, v];
        prop_assert_eq!(wrap.contains(p), upper.contains(p) || lower.contains(p));
        prop_assert_eq!(seg_row(&[p], &wrap)[0] == 255, wrap.contains(p));
    }
}

// ----------------------------------------------------------------------------------------
// Gaussian
// ----------------------------------------------------------------------------------------

#[test]
fn gaussian_of_a_single_bright_pixel() {
    // 5×5 black, pixel (2, 2) = [255, 8, 0].
    let mut src = RgbImage::zeros(5, 5).unwrap();
    src.set(2, 2, [255, 8, 0]).unwrap();
    let mut dst = RgbImage::default();
    gaussian_3x3(&src, &mut dst).unwrap();
    assert_eq!(dst.dimensions(), (5, 5));
    // Weights 4 (centre), 2 (edge neighbours), 1 (corners), out = (Σ + 8) >> 4:
    // 255: centre (1020 + 8) >> 4 = 64, edges (510 + 8) >> 4 = 32, corners (255 + 8) >> 4 = 16.
    // 8: centre (32 + 8) >> 4 = 2, edges (16 + 8) >> 4 = 1, corners 8/16 = 0.5 → 1 (half up).
    for y in 0..5usize {
        for x in 0..5usize {
            let (dx, dy) = (x.abs_diff(2), y.abs_diff(2));
            let expected = match (dx, dy) {
                (0, 0) => [64, 2, 0],
                (0, 1) | (1, 0) => [32, 1, 0],
                (1, 1) => [16, 1, 0],
                _ => [0, 0, 0],
            };
            assert_eq!(dst.get(x, y).unwrap(), expected, "({x}, {y})");
        }
    }
}

#[test]
fn gaussian_replicates_the_border() {
    // 3×3 black with (0, 0) = 160: with replication, (0, 0) is seen by taps of weight
    // 4 + 2 + 2 + 1 = 9 at (0, 0) → 9·160/16 = 90; at (1, 0) and (0, 1) by weight 2 + 1 = 3
    // → 30; at (1, 1) by weight 1 → 10; farther pixels do not see it.
    let mut src = RgbImage::zeros(3, 3).unwrap();
    src.set(0, 0, [160, 160, 160]).unwrap();
    let mut dst = RgbImage::default();
    gaussian_3x3(&src, &mut dst).unwrap();
    let expected = [[90, 30, 0], [30, 10, 0], [0, 0, 0]];
    for (y, row) in expected.iter().enumerate() {
        for (x, &e) in row.iter().enumerate() {
            assert_eq!(dst.get(x, y).unwrap(), [e; 3], "({x}, {y})");
        }
    }
}

#[test]
fn gaussian_keeps_a_constant_image_constant() {
    for (w, h) in [(7, 5), (1, 1), (1, 4), (4, 1), (2, 2), (3, 3)] {
        let src = RgbImage::from_fn(w, h, |_, _| [17, 200, 255]).unwrap();
        let mut dst = RgbImage::zeros(9, 9).unwrap(); // resized to src
        gaussian_3x3(&src, &mut dst).unwrap();
        assert_eq!(dst, src, "{w}x{h}");
    }
}

// ----------------------------------------------------------------------------------------
// binary gradient
// ----------------------------------------------------------------------------------------

#[test]
fn gradient_of_a_vertical_step_marks_the_left_column() {
    // 6×4, foreground (255) for x ≥ 3: only column 2 differs from its right neighbour.
    let src = GrayImage::from_fn(6, 4, |x, _| if x >= 3 { 255 } else { 0 }).unwrap();
    let mut dst = GrayImage::default();
    binary_gradient(&src, &mut dst).unwrap();
    assert_eq!(marked(&dst), vec![(2, 0), (2, 1), (2, 2), (2, 3)]);
    assert!(dst.as_slice().iter().all(|&v| v == 0 || v == 255));
    // The inverted step marks the same column (the marked side is always left / up).
    let inv = GrayImage::from_fn(6, 4, |x, _| if x >= 3 { 0 } else { 255 }).unwrap();
    binary_gradient(&inv, &mut dst).unwrap();
    assert_eq!(marked(&dst), vec![(2, 0), (2, 1), (2, 2), (2, 3)]);
}

#[test]
fn gradient_of_a_horizontal_step_marks_the_upper_row() {
    // 5×4, foreground for y < 2: only row 1 differs from its lower neighbour.
    let src = GrayImage::from_fn(5, 4, |_, y| if y < 2 { 255 } else { 0 }).unwrap();
    let mut dst = GrayImage::default();
    binary_gradient(&src, &mut dst).unwrap();
    assert_eq!(marked(&dst), (0..5).map(|x| (x, 1)).collect::<Vec<_>>());
}

#[test]
fn gradient_of_a_single_pixel() {
    // Foreground pixel (2, 2): it differs from its right and lower neighbours, (1, 2) from
    // its right neighbour and (2, 1) from its lower neighbour.
    let mut src = GrayImage::zeros(5, 5).unwrap();
    src.set(2, 2, 255).unwrap();
    let mut dst = GrayImage::default();
    binary_gradient(&src, &mut dst).unwrap();
    assert_eq!(marked(&dst), vec![(2, 1), (1, 2), (2, 2)]);
    // A constant image has no gradient, and neither has a 1×1 image.
    let flat = GrayImage::from_fn(4, 3, |_, _| 255).unwrap();
    binary_gradient(&flat, &mut dst).unwrap();
    assert!(marked(&dst).is_empty());
    binary_gradient(&GrayImage::new(1, 1, vec![255]).unwrap(), &mut dst).unwrap();
    assert_eq!(dst.as_slice(), &[0]);
}

// ----------------------------------------------------------------------------------------
// gradient map
// ----------------------------------------------------------------------------------------

/// exp(−d² / 2σ²) for σ = 1.5 (2σ² = 4.5), d = 0..=4:
/// 1, exp(−0.2222) = 0.800737, exp(−0.8889) = 0.411112, exp(−2) = 0.135335,
/// exp(−3.5556) = 0.028566.
const LINE_PROFILE: [f32; 5] = [1.0, 0.800_737, 0.411_112, 0.135_335, 0.028_566];

#[test]
fn gradient_map_of_a_straight_line() {
    let params = GradientMapParams::default();
    assert_eq!((params.sigma_px, params.radius), (1.5, 4));
    // 41×41 with column 20 = 255 (a vertical edge's gradient).
    let grad = GrayImage::from_fn(41, 41, |x, _| if x == 20 { 255 } else { 0 }).unwrap();
    let mut map = FloatImage::default();
    gradient_map(&grad, &mut map, &params).unwrap();
    assert_eq!(map.dimensions(), (41, 41));
    for y in 0..41 {
        // On the line: 1 (border rows too, thanks to replication), then the Gaussian
        // profile of the distance, decreasing, and exactly 0 beyond the radius.
        for (d, &expected) in LINE_PROFILE.iter().enumerate() {
            for x in [20 - d, 20 + d] {
                let v = map.get(x, y).unwrap();
                assert!((v - expected).abs() < 1e-5, "({x}, {y}): {v} vs {expected}");
            }
        }
        for x in (0..15).chain(26..41) {
            assert_eq!(map.get(x, y).unwrap(), 0.0, "({x}, {y})");
        }
    }
    // The same for a horizontal line (row 7), near the top border.
    let grad = GrayImage::from_fn(30, 20, |_, y| if y == 7 { 255 } else { 0 }).unwrap();
    gradient_map(&grad, &mut map, &params).unwrap();
    for x in [0, 15, 29] {
        for (d, &expected) in LINE_PROFILE.iter().enumerate() {
            let v = map.get(x, 7 + d).unwrap();
            assert!((v - expected).abs() < 1e-5, "({x}, {}): {v}", 7 + d);
        }
        assert_eq!(map.get(x, 12).unwrap(), 0.0);
        assert_eq!(map.get(x, 19).unwrap(), 0.0);
    }
}

#[test]
fn gradient_map_of_a_point_and_of_close_lines() {
    let params = GradientMapParams::default();
    let mut filter = GradientMapFilter::new(params).unwrap();
    let mut map = FloatImage::default();
    // A single gradient pixel maps to k[0]·k[0]·255 / (255·k[0]) = k[0] = 1 / Σ exp(−d²/4.5)
    // over d = −4..=4 = 1 / 3.751501 = 0.266560 (below 1: not an edge).
    let mut grad = GrayImage::zeros(21, 21).unwrap();
    grad.set(10, 10, 255).unwrap();
    filter.apply(&grad, &mut map).unwrap();
    assert!((map.get(10, 10).unwrap() - 0.266_560).abs() < 1e-5);
    // Diagonal neighbour: k[1]²/k[0] = 0.213445² / 0.266560 = 0.170915.
    assert!((map.get(11, 11).unwrap() - 0.170_915).abs() < 1e-5);
    assert_eq!(map.get(15, 10).unwrap(), 0.0);
    // Two adjacent lines respond 1 + 0.8007 on each: clamped to exactly 1.
    let grad = GrayImage::from_fn(21, 9, |x, _| if x == 9 || x == 10 { 255 } else { 0 }).unwrap();
    filter.apply(&grad, &mut map).unwrap();
    assert_eq!(map.get(9, 4).unwrap(), 1.0);
    assert_eq!(map.get(10, 4).unwrap(), 1.0);
    assert!(map.as_slice().iter().all(|&v| (0.0..=1.0).contains(&v)));
    // The half kernel is normalised: k0 + 2 Σ k_d = 1.
    let k = params.half_kernel().unwrap();
    assert!((k[0] + 2.0 * k[1..].iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert!((k[0] - 0.266_560).abs() < 1e-6);
}

#[test]
fn gradient_map_of_a_step_edge() {
    // Step → binary gradient → map: the marked column maps to 1, and the values decrease
    // with the distance from it.
    let step = GrayImage::from_fn(32, 16, |x, _| if x >= 16 { 255 } else { 0 }).unwrap();
    let mut grad = GrayImage::default();
    binary_gradient(&step, &mut grad).unwrap();
    let mut map = FloatImage::default();
    gradient_map(&grad, &mut map, &GradientMapParams::default()).unwrap();
    let row: Vec<f32> = (0..32).map(|x| map.get(x, 8).unwrap()).collect();
    assert!((row[15] - 1.0).abs() < 1e-5);
    for d in 1..=4 {
        assert!(row[15 + d] < row[15 + d - 1] && row[15 - d] < row[15 - d + 1]);
    }
    assert_eq!(row[20], 0.0);
    assert_eq!(row[10], 0.0);
}

// ----------------------------------------------------------------------------------------
// pipeline
// ----------------------------------------------------------------------------------------

const GRAY: [u8; 3] = [128, 128, 128];
const SHIRT: [u8; 3] = [40, 60, 200]; // HSV (116, 204, 200), in shirt(120, 15)
const SKIN: [u8; 3] = [224, 172, 140]; // HSV (11, 96, 224), in skin()

/// Shirt rectangle x ∈ [20, 60), y ∈ [28, 56); skin disc (head) centre (40, 14), radius 9.
fn disc_dist(x: usize, y: usize) -> f64 {
    ((x as f64 - 40.0).powi(2) + (y as f64 - 14.0).powi(2)).sqrt()
}

/// Chebyshev distance of pixel (x, y) outside (> 0) or inside (≤ 0) the rectangle.
fn rect_inside_by(x: usize, y: usize) -> i64 {
    let (x, y) = (x as i64, y as i64);
    // Distance to the nearest edge, positive inside.
    (x - 20).min(59 - x).min(y - 28).min(55 - y)
}

fn synthetic_frame() -> RgbImage {
    RgbImage::from_fn(80, 60, |x, y| {
        if disc_dist(x, y) <= 9.0 {
            SKIN
        } else if rect_inside_by(x, y) >= 0 {
            SHIRT
        } else {
            GRAY
        }
    })
    .unwrap()
}

#[test]
fn pipeline_on_a_synthetic_frame() {
    let frame = synthetic_frame();
    let mut p = Pipeline::new(PipelineParams::default()).unwrap();
    assert_eq!(p.timings(), StageTimings::default());
    assert!(p.gradient_map().is_empty());
    p.process(&frame).unwrap();
    assert!(p.timings().total() > Duration::ZERO);

    // Uniform regions keep their colour through the blur and their HSV.
    assert_eq!(p.smoothed().get(40, 42).unwrap(), SHIRT);
    assert_eq!(p.hsv().get(40, 42).unwrap(), [116, 204, 200]);
    assert_eq!(p.hsv().get(40, 14).unwrap(), [11, 96, 224]);
    assert_eq!(p.hsv().get(2, 2).unwrap(), [0, 0, 128]);

    for y in 0..60 {
        for x in 0..80 {
            let (skin, fg) = (
                p.skin().get(x, y).unwrap(),
                p.foreground().get(x, y).unwrap(),
            );
            let (dd, ri) = (disc_dist(x, y), rect_inside_by(x, y));
            // Away from the blurred boundaries (± 1 px) the masks are exact.
            if dd <= 8.0 {
                assert_eq!((skin, fg), (255, 255), "disc ({x}, {y})");
            } else if ri >= 1 {
                assert_eq!((skin, fg), (0, 255), "shirt ({x}, {y})");
            } else if dd >= 10.5 && ri <= -2 {
                assert_eq!((skin, fg), (0, 0), "background ({x}, {y})");
            }
            // Gradient pixels lie next to a boundary only.
            if p.gradient().get(x, y).unwrap() != 0 {
                assert!(
                    (7.5..=10.5).contains(&dd) || (-2..=1).contains(&ri),
                    "gradient at ({x}, {y})"
                );
            }
        }
    }
    // Each row crossing the rectangle's left edge has a gradient pixel at x ∈ 18..=20, and
    // the map is 1 there (a straight edge).
    for y in 32..52 {
        let xs: Vec<usize> = (16..24)
            .filter(|&x| p.gradient().get(x, y).unwrap() != 0)
            .collect();
        assert_eq!(xs.len(), 1, "row {y}: {xs:?}");
        assert!((18..=20).contains(&xs[0]), "row {y}: {xs:?}");
        assert!((p.gradient_map().get(xs[0], y).unwrap() - 1.0).abs() < 1e-5);
    }
    // Far from every edge the map is 0 (rectangle centre, background corner).
    assert_eq!(p.gradient_map().get(40, 42).unwrap(), 0.0);
    assert_eq!(p.gradient_map().get(2, 58).unwrap(), 0.0);
    // The head's outline is an edge: the top of the disc (40, 5) is 9 px above its centre.
    assert!((2..9).any(|y| p.gradient().get(40, y).unwrap() != 0));

    // Skin area ≈ π·9² = 254 px (the discrete disc has 253 pixels; the blurred boundary
    // may move by a pixel).
    let area = p.skin().count_nonzero();
    assert!((200..=310).contains(&area), "skin area {area}");

    // The stages equal the free functions chained by hand.
    let mut smoothed = RgbImage::default();
    gaussian_3x3(&frame, &mut smoothed).unwrap();
    let mut hsv = HsvImage::default();
    rgb_to_hsv(&smoothed, &mut hsv).unwrap();
    let (mut skin, mut fg) = (GrayImage::default(), GrayImage::default());
    segment(&hsv, &HsvInterval::skin(), &mut skin).unwrap();
    segment(&hsv, &HsvInterval::shirt(120, 15).unwrap(), &mut fg).unwrap();
    let fg_or_skin = GrayImage::new(
        80,
        60,
        fg.as_slice()
            .iter()
            .zip(skin.as_slice())
            .map(|(a, b)| a | b)
            .collect(),
    )
    .unwrap();
    let mut grad = GrayImage::default();
    binary_gradient(&fg_or_skin, &mut grad).unwrap();
    let mut map = FloatImage::default();
    gradient_map(&grad, &mut map, &GradientMapParams::default()).unwrap();
    assert_eq!(p.smoothed(), &smoothed);
    assert_eq!(p.hsv(), &hsv);
    assert_eq!(p.skin(), &skin);
    assert_eq!(p.foreground(), &fg_or_skin);
    assert_eq!(p.gradient(), &grad);
    assert_eq!(p.gradient_map(), &map);

    // Without skin in the foreground the head is not foreground and has no outline.
    let mut shirt_only = Pipeline::new(PipelineParams {
        foreground_includes_skin: false,
        ..PipelineParams::default()
    })
    .unwrap();
    shirt_only.process(&frame).unwrap();
    assert_eq!(shirt_only.foreground(), &fg);
    assert_eq!(shirt_only.skin(), &skin);
    assert_eq!(shirt_only.foreground().get(40, 14).unwrap(), 0);
    assert!((2..26).all(|y| shirt_only.gradient().get(40, y).unwrap() == 0));
}

fn buffer_ptrs(p: &Pipeline) -> [usize; 6] {
    [
        p.smoothed().as_slice().as_ptr() as usize,
        p.hsv().as_slice().as_ptr() as usize,
        p.skin().as_slice().as_ptr() as usize,
        p.foreground().as_slice().as_ptr() as usize,
        p.gradient().as_slice().as_ptr() as usize,
        p.gradient_map().as_slice().as_ptr() as usize,
    ]
}

fn assert_same_outputs(a: &Pipeline, b: &Pipeline) {
    assert_eq!(a.smoothed(), b.smoothed());
    assert_eq!(a.hsv(), b.hsv());
    assert_eq!(a.skin(), b.skin());
    assert_eq!(a.foreground(), b.foreground());
    assert_eq!(a.gradient(), b.gradient());
    assert_eq!(a.gradient_map(), b.gradient_map());
}

#[test]
fn reused_pipeline_matches_a_fresh_one() {
    let a = synthetic_frame();
    // Frame B: same size, shirt moved and a second skin disc (a hand).
    let b = RgbImage::from_fn(80, 60, |x, y| {
        let hand = ((x as f64 - 12.0).powi(2) + (y as f64 - 40.0).powi(2)).sqrt() <= 5.0;
        if hand || disc_dist(x, y) <= 7.0 {
            SKIN
        } else if (25..70).contains(&x) && (30..58).contains(&y) {
            SHIRT
        } else {
            GRAY
        }
    })
    .unwrap();
    // Frame C: a smaller image (the buffers shrink).
    let c = RgbImage::from_fn(50, 37, |x, y| if x > y { SHIRT } else { SKIN }).unwrap();

    let params = PipelineParams::default();
    let mut reused = Pipeline::new(params).unwrap();
    reused.process(&a).unwrap();
    let ptrs = buffer_ptrs(&reused);
    for frame in [&b, &a, &c, &b] {
        reused.process(frame).unwrap();
        let mut fresh = Pipeline::new(params).unwrap();
        fresh.process(frame).unwrap();
        assert_same_outputs(&reused, &fresh);
        // Same or smaller frames reuse every buffer.
        assert_eq!(buffer_ptrs(&reused), ptrs);
    }
    assert_eq!(reused.gradient_map().dimensions(), (80, 60));
}
