//! Figures: PNG and SVG through plotters, with one embedded font (DejaVu Sans, from Debian's
//! fonts-dejavu-core; licence in `assets/DejaVu-LICENSE`) so rendering needs no system fonts.
//!
//! A figure is any type implementing [`Plot`]; [`save`] renders it to `<stem>.png` and
//! `<stem>.svg`, each written atomically. [`XyPlot`] covers the common case of curves, points,
//! error bars and step histograms on linear or log axes.

pub mod lattice;
pub mod maps;
pub mod mock;
pub mod sections;
pub mod sky;

use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Font family name registered for all figures.
pub const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// Registers the embedded font once (idempotent, thread-safe).
pub(crate) fn init_fonts() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
            .unwrap_or_else(|_| panic!("embedded DejaVuSans.ttf is a valid font"));
    });
}

/// A figure that can draw itself on any plotters backend.
pub trait Plot {
    /// Draws the whole figure on `root`. Errors are reported as text.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Input(format!("rendering {}: {e}", path.display()))
}

pub use crate::output::figure_path;

/// Renders `plot` to `<stem>.png` and `<stem>.svg` (size `w` x `h` pixels); returns both paths.
pub fn save<P: Plot>(plot: &P, stem: &Path, w: u32, h: u32) -> Result<Vec<PathBuf>> {
    init_fonts();
    if stem.as_os_str().as_encoded_bytes().ends_with(b"/") || stem.is_dir() {
        return Err(Error::Input(format!(
            "figure stem {} names a directory: give a file name (written as <stem>.png and \
             <stem>.svg)",
            stem.display()
        )));
    }
    let png = figure_path(stem, "png");
    let svg = figure_path(stem, "svg");
    // PNG: rendered into a memory buffer, encoded, then written atomically.
    let mut buf = vec![255u8; (w as usize) * (h as usize) * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&png, e))?;
        plot.draw(&root).map_err(|e| plot_err(&png, e))?;
        root.present().map_err(|e| plot_err(&png, e))?;
    }
    let img = image::RgbImage::from_raw(w, h, buf).ok_or_else(|| plot_err(&png, "buffer size"))?;
    let mut encoded = Vec::new();
    image::DynamicImage::ImageRgb8(img)
        .write_to(
            &mut std::io::Cursor::new(&mut encoded),
            image::ImageFormat::Png,
        )
        .map_err(|e| plot_err(&png, e))?;
    crate::output::write_atomic(&png, |f| f.write_all(&encoded))?;
    // SVG: rendered into a string.
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(&svg, e))?;
        plot.draw(&root).map_err(|e| plot_err(&svg, e))?;
        root.present().map_err(|e| plot_err(&svg, e))?;
    }
    crate::output::write_atomic(&svg, |f| f.write_all(text.as_bytes()))?;
    Ok(vec![png, svg])
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Style {
    Line,
    Dashed,
    Points,
    /// Points with symmetric vertical error bars (the third value of each point).
    ErrorBars,
    /// A step histogram: points are (left edge, value); the last point closes the last bin.
    Step,
}

/// One series of an [`XyPlot`]: points `(x, y, yerr)`.
#[derive(Debug, Clone)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64, f64)>,
    pub style: Style,
    pub color: RGBColor,
}

impl Series {
    /// A series from `(x, y)` pairs (no errors).
    pub fn new(
        label: &str,
        xy: impl IntoIterator<Item = (f64, f64)>,
        style: Style,
        color: RGBColor,
    ) -> Self {
        Series {
            label: label.to_string(),
            points: xy.into_iter().map(|(x, y)| (x, y, 0.0)).collect(),
            style,
            color,
        }
    }
}

/// A 2D plot of curves, points, error bars and step histograms, with title, axis labels (give
/// units in them) and a legend.
#[derive(Debug, Clone)]
pub struct XyPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub log_x: bool,
    pub log_y: bool,
    /// Axis ranges; computed from the data when `None`.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Vertical marker lines `(x, label)`.
    pub vlines: Vec<(f64, String)>,
}

impl XyPlot {
    /// An empty plot with a title and axis labels.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        XyPlot {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            log_x: false,
            log_y: false,
            x_range: None,
            y_range: None,
            vlines: Vec::new(),
        }
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let ok = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for &(x, y, e) in &s.points {
                if ok(x, self.log_x) {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                }
                for v in [y - e, y + e] {
                    if ok(v, self.log_y) {
                        y0 = y0.min(v);
                        y1 = y1.max(v);
                    }
                }
            }
        }
        let pad = |a: f64, b: f64, log: bool| {
            if !(a.is_finite() && b.is_finite()) {
                return if log { (0.1, 10.0) } else { (0.0, 1.0) };
            }
            if log {
                (a / 1.5, b * 1.5)
            } else if a == b {
                (a - 0.5, b + 0.5)
            } else {
                let d = (b - a) * 0.05;
                (a - d, b + d)
            }
        };
        (
            self.x_range.unwrap_or_else(|| pad(x0, x1, self.log_x)),
            self.y_range.unwrap_or_else(|| {
                let (a, b) = pad(y0, y1, self.log_y);
                if !self.log_y && y0 >= 0.0 {
                    (a.max(0.0), b)
                } else {
                    (a, b)
                }
            }),
        )
    }
}

macro_rules! draw_xy {
    ($self:ident, $root:ident, $chart:ident) => {{
        $chart
            .configure_mesh()
            .x_desc($self.x_label.as_str())
            .y_desc($self.y_label.as_str())
            .x_labels(8)
            .y_labels(8)
            .label_style((FONT, 16))
            .axis_desc_style((FONT, 18))
            .draw()
            .map_err(|e| e.to_string())?;
        let (_, (y0, y1)) = $self.ranges();
        for (x, label) in &$self.vlines {
            let anno = $chart
                .draw_series(LineSeries::new(
                    vec![(*x, y0), (*x, y1)],
                    BLACK.mix(0.6).stroke_width(1),
                ))
                .map_err(|e| e.to_string())?;
            if !label.is_empty() {
                anno.label(label.as_str())
                    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.6)));
            }
        }
        for s in &$self.series {
            let c = s.color;
            let pts: Vec<(f64, f64)> = s.points.iter().map(|p| (p.0, p.1)).collect();
            let anno = match s.style {
                Style::Line => $chart.draw_series(LineSeries::new(pts, c.stroke_width(2))),
                Style::Dashed => {
                    $chart.draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                }
                Style::Points => {
                    $chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                }
                Style::ErrorBars => {
                    $chart
                        .draw_series(s.points.iter().map(|&(x, y, e)| {
                            ErrorBar::new_vertical(x, y - e, y, y + e, c.filled(), 6)
                        }))
                        .map_err(|e| e.to_string())?;
                    $chart.draw_series(pts.into_iter().map(|p| Circle::new(p, 3, c.filled())))
                }
                Style::Step => {
                    let mut path = Vec::with_capacity(2 * pts.len());
                    for w in pts.windows(2) {
                        path.push((w[0].0, w[0].1));
                        path.push((w[1].0, w[0].1));
                    }
                    $chart.draw_series(LineSeries::new(path, c.stroke_width(2)))
                }
            }
            .map_err(|e| e.to_string())?;
            if !s.label.is_empty() {
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
        $chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }};
}

impl Plot for XyPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(self.title.as_str(), (FONT, 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80);
        match (self.log_x, self.log_y) {
            (false, false) => {
                let mut chart = builder
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(|e| e.to_string())?;
                draw_xy!(self, root, chart);
            }
            (false, true) => {
                let mut chart = builder
                    .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                    .map_err(|e| e.to_string())?;
                draw_xy!(self, root, chart);
            }
            (true, false) => {
                let mut chart = builder
                    .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
                    .map_err(|e| e.to_string())?;
                draw_xy!(self, root, chart);
            }
            (true, true) => {
                let mut chart = builder
                    .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
                    .map_err(|e| e.to_string())?;
                draw_xy!(self, root, chart);
            }
        }
        Ok(())
    }
}

/// A palette of distinguishable colours for series.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 90, 181),
    RGBColor(220, 50, 32),
    RGBColor(0, 140, 70),
    RGBColor(150, 60, 170),
    RGBColor(230, 140, 0),
    RGBColor(60, 60, 60),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn xy_plot_renders_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("voronet-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let mut p = XyPlot::new("test: y = x^2", "x [Mpc]", "y [Mpc^2]");
        p.series.push(Series::new(
            "x^2",
            (0..50).map(|i| (i as f64, (i * i) as f64)),
            Style::Line,
            PALETTE[0],
        ));
        let files = save(&p, &dir.join("t"), 400, 300).unwrap();
        // Stems keep their dots; a given .png/.svg suffix is replaced, not doubled.
        assert_eq!(
            figure_path(Path::new("a/z0.04"), "png"),
            Path::new("a/z0.04.png")
        );
        assert_eq!(
            figure_path(Path::new("a/fig.png"), "svg"),
            Path::new("a/fig.svg")
        );
        assert_eq!(figure_path(Path::new("fig"), "png"), Path::new("fig.png"));
        let png = std::fs::read(&files[0]).unwrap();
        // PNG signature and a non-trivial size: the figure was drawn, not left blank.
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        assert!(png.len() > 2000, "png is {} bytes", png.len());
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(svg.contains("<svg") && svg.contains("x [Mpc]"));
        if std::env::var_os("VORONET_KEEP_PLOTS").is_none() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
    }
}
