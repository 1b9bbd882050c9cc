//! Figures for the results pages: line and point plots written as PNG with plotters.
//!
//! Text is drawn with DejaVu Sans embedded in the binary (`assets/`), so figures look
//! the same on every machine and need no system fonts.

use anyhow::{anyhow, bail, Result};
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Points joined by straight lines, in the order given.
    Line,
    /// Unjoined markers.
    Points,
}

/// One labelled data series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// `(x, y)` points; all finite.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
}

/// A 2-D plot of one or more series.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File-safe name: the PNG is `fig/<paper>[.quick]-<name>.png`.
    pub name: String,
    /// Title drawn above the plot.
    pub title: String,
    /// x-axis label, with unit.
    pub x_label: String,
    /// y-axis label, with unit.
    pub y_label: String,
    /// The data.
    pub series: Vec<Series>,
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The embedded font is a valid TTF; a failure would only lose the text.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("../assets/DejaVuSans.ttf"),
        );
    });
}

/// The range of `values` widened by 5 % on each side (±1 around a single value).
fn padded_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let span = hi - lo;
    if span > 0.0 {
        (lo - 0.05 * span)..(hi + 0.05 * span)
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
        (lo - pad)..(hi + pad)
    }
}

impl Figure {
    /// Checks that the figure has a file-safe name and at least one point, all finite.
    pub fn check(&self) -> Result<()> {
        if self.name.is_empty()
            || !self
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            bail!("figure name {:?} is not file-safe", self.name);
        }
        if self.series.iter().all(|s| s.points.is_empty()) {
            bail!("figure {:?} has no data", self.name);
        }
        for s in &self.series {
            if let Some(p) = s
                .points
                .iter()
                .find(|(x, y)| !x.is_finite() || !y.is_finite())
            {
                bail!(
                    "figure {:?}, series {:?}: non-finite point {p:?}",
                    self.name,
                    s.label
                );
            }
        }
        Ok(())
    }

    /// Draws the figure into a PNG of `width × height` pixels.
    pub fn write_png(&self, path: &Path, width: u32, height: u32) -> Result<()> {
        self.check()?;
        register_font();
        let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let pts = || self.series.iter().flat_map(|s| s.points.iter());
        let xr = padded_range(pts().map(|p| p.0));
        let yr = padded_range(pts().map(|p| p.1));
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        for (i, s) in self.series.iter().enumerate() {
            let color = Palette99::pick(i).to_rgba();
            let legend = move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            };
            match s.style {
                Style::Line => chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        color.stroke_width(2),
                    ))
                    .map_err(|e| err(&e))?
                    .label(&s.label)
                    .legend(legend),
                Style::Points => chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, 3, color.filled())))
                    .map_err(|e| err(&e))?
                    .label(&s.label)
                    .legend(legend),
            };
        }
        chart
            .configure_series_labels()
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
