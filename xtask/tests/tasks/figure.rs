use plotters::style::RGBColor;
use xtask::figure::*;

fn fig() -> Figure {
    Figure {
        name: "error-vs-n".into(),
        title: "Error vs. number of examples".into(),
        x_label: "examples".into(),
        y_label: "error (cm)".into(),
        series: vec![
            Series {
                label: "ours".into(),
                points: (1..20).map(|i| (i as f64, 10.0 / i as f64)).collect(),
                style: Style::Line,
            },
            Series {
                label: "paper".into(),
                points: vec![(5.0, 2.5), (10.0, 1.2)],
                style: Style::Points,
            },
        ],
    }
}

#[test]
fn writes_a_png_with_drawn_content() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("f.png");
    fig().write_png(&path, 640, 400).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // A blank 640x400 white PNG compresses to well under 2 kB; lines, text and
    // legend make it several times larger.
    assert!(
        bytes.len() > 8_000,
        "suspiciously small PNG: {} bytes",
        bytes.len()
    );
}

#[test]
fn heat_maps_render_and_validate() {
    let xs: Vec<f64> = (0..20).map(|i| i as f64 * 0.1).collect();
    let ys: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
    let values: Vec<f64> = ys
        .iter()
        .flat_map(|y| xs.iter().map(move |x| x * y))
        .collect();
    let mut h = HeatMap {
        name: "map".into(),
        title: "error".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        xs,
        ys,
        values,
        value_label: "cm".into(),
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("h.png");
    h.write_png(&path, 640, 400).unwrap();
    assert!(std::fs::metadata(&path).unwrap().len() > 5_000);
    assert_eq!(colormap(0.0), RGBColor(68, 1, 84));
    assert_eq!(colormap(1.0), RGBColor(253, 231, 37));
    h.values.pop();
    assert!(h.check().is_err());
}

#[test]
fn rgb_images_keep_their_pixels_and_validate() {
    let (w, h) = (64u32, 48u32);
    let rgb: Vec<u8> = (0..w * h)
        .flat_map(|i| [(i % w) as u8 * 4, (i / w) as u8 * 5, 200])
        .collect();
    let mut img = RgbImageFig {
        name: "tiles".into(),
        title: "frames".into(),
        width: w,
        height: h,
        rgb,
        labels: vec![(2, 30, "frame 3".into())],
    };
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("i.png");
    img.write_png(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    // The IHDR chunk holds the size: width and height big-endian at bytes 16..24.
    assert_eq!(&bytes[16..20], &w.to_be_bytes());
    assert_eq!(&bytes[20..24], &h.to_be_bytes());
    img.rgb.pop();
    assert!(img.check().is_err());
    img.rgb.push(0);
    img.name = "a/b".into();
    assert!(img.check().is_err());
}

#[test]
fn bad_figures_are_errors() {
    let mut f = fig();
    f.series[0].points.push((f64::NAN, 1.0));
    assert!(f.check().is_err());
    let mut f = fig();
    f.name = "../x".into();
    assert!(f.check().is_err());
    let mut f = fig();
    f.series.clear();
    assert!(f.check().is_err());
}

#[test]
fn ranges_are_padded_and_never_empty() {
    let r = padded_range([0.0, 10.0].into_iter());
    assert!(r.start < 0.0 && r.end > 10.0);
    let r = padded_range([3.0].into_iter());
    assert!(r.start < 3.0 && r.end > 3.0);
    let r = padded_range([0.0].into_iter());
    assert_eq!(r, -1.0..1.0);
}
