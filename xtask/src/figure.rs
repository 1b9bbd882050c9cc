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
pub fn padded_range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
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

/// Fails unless `name` is a non-empty file-safe stem (ASCII letters, digits, `-`, `_`).
fn check_name(kind: &str, name: &str) -> Result<()> {
    if name.is_empty()
        || !name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
    {
        bail!("{kind} name {name:?} is not file-safe");
    }
    Ok(())
}

impl Figure {
    /// Checks that the figure has a file-safe name and at least one point, all finite.
    pub fn check(&self) -> Result<()> {
        check_name("figure", &self.name)?;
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

/// A scalar field over a regular grid, drawn as coloured cells with a colour bar.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// File-safe name: the PNG is `fig/<paper>[.quick]-<name>.png`.
    pub name: String,
    /// Title.
    pub title: String,
    /// x-axis label, with unit.
    pub x_label: String,
    /// y-axis label, with unit.
    pub y_label: String,
    /// Cell centres along x (increasing).
    pub xs: Vec<f64>,
    /// Cell centres along y (increasing).
    pub ys: Vec<f64>,
    /// Values, row-major over `ys × xs`: `values[iy * xs.len() + ix]`.
    pub values: Vec<f64>,
    /// Label of the colour scale, with unit.
    pub value_label: String,
}

/// A colour from dark blue (0) through green to yellow (1), viridis-like.
pub fn colormap(u: f64) -> RGBColor {
    let stops = [
        (0.0, (68.0, 1.0, 84.0)),
        (0.25, (59.0, 82.0, 139.0)),
        (0.5, (33.0, 145.0, 140.0)),
        (0.75, (94.0, 201.0, 98.0)),
        (1.0, (253.0, 231.0, 37.0)),
    ];
    let u = u.clamp(0.0, 1.0);
    let k = stops
        .iter()
        .rposition(|s| s.0 <= u)
        .unwrap_or(0)
        .min(stops.len() - 2);
    let (a, b) = (stops[k], stops[k + 1]);
    let w = (u - a.0) / (b.0 - a.0);
    let mix = |x: f64, y: f64| (x + w * (y - x)).round().clamp(0.0, 255.0) as u8;
    RGBColor(
        mix(a.1 .0, b.1 .0),
        mix(a.1 .1, b.1 .1),
        mix(a.1 .2, b.1 .2),
    )
}

impl HeatMap {
    /// Checks the name, the grid and that every value is finite.
    pub fn check(&self) -> Result<()> {
        check_name("heat map", &self.name)?;
        if self.xs.len() < 2 || self.ys.len() < 2 {
            bail!("heat map {:?} needs at least a 2 × 2 grid", self.name);
        }
        if self.values.len() != self.xs.len() * self.ys.len() {
            bail!(
                "heat map {:?}: {} values for a {} × {} grid",
                self.name,
                self.values.len(),
                self.xs.len(),
                self.ys.len()
            );
        }
        if let Some(v) = self.values.iter().find(|v| !v.is_finite()) {
            bail!("heat map {:?}: non-finite value {v}", self.name);
        }
        Ok(())
    }

    /// Draws the map into a PNG of `width × height` pixels (colour scale from the
    /// minimum to the 99th percentile, so one outlier does not wash out the map).
    pub fn write_png(&self, path: &Path, width: u32, height: u32) -> Result<()> {
        self.check()?;
        register_font();
        let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        let mut sorted = self.values.clone();
        sorted.sort_by(f64::total_cmp);
        let lo = sorted[0];
        let hi = sorted[((sorted.len() - 1) as f64 * 0.99) as usize].max(lo + 1e-12);
        let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let (main, bar) = root.split_horizontally(width.saturating_sub(110));
        let (nx, ny) = (self.xs.len(), self.ys.len());
        let dx = (self.xs[nx - 1] - self.xs[0]) / (nx - 1) as f64;
        let dy = (self.ys[ny - 1] - self.ys[0]) / (ny - 1) as f64;
        let xr = (self.xs[0] - dx / 2.0)..(self.xs[nx - 1] + dx / 2.0);
        let yr = (self.ys[0] - dy / 2.0)..(self.ys[ny - 1] + dy / 2.0);
        let mut chart = ChartBuilder::on(&main)
            .caption(&self.title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(self.ys.iter().enumerate().flat_map(|(iy, &y)| {
                self.xs.iter().enumerate().map(move |(ix, &x)| {
                    let v = self.values[iy * nx + ix];
                    let c = colormap((v - lo) / (hi - lo));
                    Rectangle::new(
                        [(x - dx / 2.0, y - dy / 2.0), (x + dx / 2.0, y + dy / 2.0)],
                        c.filled(),
                    )
                })
            }))
            .map_err(|e| err(&e))?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(52)
            .margin_right(8)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| err(&e))?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.value_label)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| err(&e))?;
        let steps = 100;
        cb.draw_series((0..steps).map(|k| {
            let a = lo + (hi - lo) * k as f64 / steps as f64;
            let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                colormap(k as f64 / steps as f64).filled(),
            )
        }))
        .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }
}

/// An RGB picture (e.g. camera images with an overlay, tiled), written as a PNG of its
/// own size, with optional text labels drawn on it.
#[derive(Debug, Clone, PartialEq)]
pub struct RgbImageFig {
    /// File-safe name: the PNG is `fig/<paper>[.quick]-<name>.png`.
    pub name: String,
    /// Title (the caption on the results page; not drawn into the image).
    pub title: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major, interleaved `R, G, B` samples, `3 · width · height` of them.
    pub rgb: Vec<u8>,
    /// Text drawn on the picture: top-left pixel `(x, y)` of each label and its text.
    pub labels: Vec<(i32, i32, String)>,
}

impl RgbImageFig {
    /// Checks the name and that the samples fill the picture.
    pub fn check(&self) -> Result<()> {
        check_name("image", &self.name)?;
        if self.width == 0 || self.height == 0 {
            bail!("image {:?} is empty", self.name);
        }
        let expected = 3 * self.width as usize * self.height as usize;
        if self.rgb.len() != expected {
            bail!(
                "image {:?}: {} samples for {} × {} RGB pixels ({expected})",
                self.name,
                self.rgb.len(),
                self.width,
                self.height
            );
        }
        Ok(())
    }

    /// Writes the picture as a PNG of `width × height` pixels, with its labels in white
    /// on a dark box.
    pub fn write_png(&self, path: &Path) -> Result<()> {
        self.check()?;
        register_font();
        let err = |e: &dyn std::fmt::Display| anyhow!("drawing {}: {e}", path.display());
        let mut backend = BitMapBackend::new(path, (self.width, self.height));
        backend
            .blit_bitmap((0, 0), (self.width, self.height), &self.rgb)
            .map_err(|e| err(&e))?;
        let root = backend.into_drawing_area();
        let font = ("sans-serif", 14).into_font().color(&WHITE);
        for (x, y, text) in &self.labels {
            let (w, h) = root.estimate_text_size(text, &font).map_err(|e| err(&e))?;
            root.draw(&Rectangle::new(
                [(*x, *y), (x + w as i32 + 6, y + h as i32 + 4)],
                BLACK.mix(0.6).filled(),
            ))
            .map_err(|e| err(&e))?;
            root.draw_text(text, &font, (x + 3, y + 2))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
        Ok(())
    }
}
