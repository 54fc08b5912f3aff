//! Figures of sections: polylines in a plane drawn with equal scales on both axes (the plane
//! cut and the slice seen from above), plus the Hammer-Aitoff map of a sphere section.

use crate::plots::sky::{SkyCurve, SkyMap};
use crate::plots::{FONT, Plot};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Polylines in the (x, y) plane with equal axis scales.
#[derive(Debug, Clone)]
pub struct LinesPlot {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    /// Data window ((x0, x1), (y0, y1)).
    pub window: ((f64, f64), (f64, f64)),
    /// The section's lines (thin, dark).
    pub lines: Vec<Vec<(f64, f64)>>,
    /// Outlines of the region (strip edges, distance arcs), drawn in grey.
    pub outlines: Vec<Vec<(f64, f64)>>,
    pub color: RGBColor,
    /// Points drawn under the lines (e.g. lattice face pixels), each set with a legend entry.
    pub dots: Vec<Dots>,
    /// Legend entry of the lines (drawn only when there are dots).
    pub line_label: String,
}

/// A set of points of a [`LinesPlot`].
#[derive(Debug, Clone)]
pub struct Dots {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Marker radius in pixels (1: single pixels).
    pub size: u32,
}

impl Plot for LinesPlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let ((x0, x1), (y0, y1)) = self.window;
        let mut chart = ChartBuilder::on(root)
            .caption(self.title.as_str(), (FONT, 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(90)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .x_labels(7)
            .y_labels(7)
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 17))
            .draw()
            .map_err(|e| e.to_string())?;
        let grey = RGBColor(150, 150, 150);
        for o in &self.outlines {
            chart
                .draw_series(LineSeries::new(o.clone(), grey.stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
        for d in &self.dots {
            let (c, r) = (d.color, d.size);
            let a = if r <= 1 {
                chart
                    .draw_series(d.points.iter().map(|&p| Pixel::new(p, c.filled())))
                    .map_err(|e| e.to_string())?
            } else {
                chart
                    .draw_series(d.points.iter().map(|&p| Circle::new(p, r, c.filled())))
                    .map_err(|e| e.to_string())?
            };
            a.label(d.label.as_str())
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
        }
        for (k, l) in self.lines.iter().enumerate() {
            let a = chart
                .draw_series(LineSeries::new(l.clone(), self.color.stroke_width(1)))
                .map_err(|e| e.to_string())?;
            if k == 0 && !self.dots.is_empty() {
                let c = self.color;
                a.label(self.line_label.as_str()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            }
        }
        if !self.dots.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 15))
                .draw()
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Pixel size for a window at a given width, keeping equal scales (plus axis margins).
pub fn size_for(window: ((f64, f64), (f64, f64)), width: u32) -> (u32, u32) {
    let ((x0, x1), (y0, y1)) = window;
    let plot_w = width as f64 - 120.0;
    let h = plot_w * (y1 - y0) / (x1 - x0) + 110.0;
    (width, h.clamp(250.0, 2000.0) as u32)
}

/// Outline of azimuth strips about `o` out to `r_max` (radial edges and the far arc).
pub(crate) fn strip_outlines(
    o: [f64; 2],
    strips: &[(f64, f64)],
    r_max: f64,
) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    for &(a, b) in strips {
        let mut l = vec![(o[0], o[1])];
        let n = 120;
        for i in 0..=n {
            let p = a + (b - a) * i as f64 / n as f64;
            l.push((o[0] + r_max * p.cos(), o[1] + r_max * p.sin()));
        }
        l.push((o[0], o[1]));
        out.push(l);
    }
    out
}

/// A Hammer-Aitoff map of sphere-section arcs: each arc is a curve sampled every `step_deg`
/// degrees of its own angle (endpoints exact, so neighbouring arcs meet at the cusps).
pub fn sphere_map(
    arcs: &[crate::sections::sphere::Arc],
    title: &str,
    note: &str,
    step_deg: f64,
) -> SkyMap {
    let mut map = SkyMap::galactic(title);
    map.lon_name = "longitude".into();
    map.lat_name = "latitude".into();
    map.lon_increases_left = false;
    map.note = note.into();
    let color = RGBColor(0, 60, 140);
    for (k, a) in arcs.iter().enumerate() {
        let n = ((a.t1 - a.t0).to_degrees() / step_deg).ceil().max(1.0) as usize;
        map.curves.push(SkyCurve {
            label: if k == 0 {
                "faces ∩ sphere (exact arcs)".into()
            } else {
                String::new()
            },
            lon_lat: a.lon_lat(n),
            color,
        });
    }
    map
}

/// Square window about `o` of half-width `r` (with a small margin).
fn window(o: [f64; 2], r: f64) -> ((f64, f64), (f64, f64)) {
    let m = 1.05 * r;
    ((o[0] - m, o[0] + m), (o[1] - m, o[1] + m))
}

/// The plane cut (the paper's cut_middle): network segments, optionally restricted to azimuth
/// strips about `observer` out to `r_max` (`strips` empty: the whole plane within r_max).
pub fn plane_figure(
    section: &crate::sections::plane::PlaneSection,
    observer: [f64; 2],
    strips: &[(f64, f64)],
    r_max: f64,
    title: &str,
    unit: &str,
) -> LinesPlot {
    let mut lines = Vec::new();
    for s in section.network() {
        if strips.is_empty() {
            let inside = |p: [f64; 2]| {
                (p[0] - observer[0]).abs() <= r_max && (p[1] - observer[1]).abs() <= r_max
            };
            if inside(s.a) || inside(s.b) {
                lines.push(vec![(s.a[0], s.a[1]), (s.b[0], s.b[1])]);
            }
        } else {
            for (a, b) in crate::sections::plane::clip_to_strips(s, observer, strips, r_max) {
                lines.push(vec![(a[0], a[1]), (b[0], b[1])]);
            }
        }
    }
    LinesPlot {
        title: title.into(),
        x_label: format!("X [{unit}]"),
        y_label: format!("Y [{unit}]"),
        window: window(observer, r_max),
        lines,
        outlines: if strips.is_empty() {
            Vec::new()
        } else {
            strip_outlines(observer, strips, r_max)
        },
        color: RGBColor(0, 0, 0),
        dots: Vec::new(),
        line_label: String::new(),
    }
}

/// The slice cut (the paper's voro_fetta_tutte): the boundary of every face's part inside the
/// slice, projected on the X-Y plane (curves sampled every ~1/40 of their parameter range).
pub fn slice_figure(
    faces: &[crate::sections::slice::FaceInSlice],
    slice: &crate::sections::slice::Slice,
    title: &str,
    unit: &str,
) -> LinesPlot {
    let o = slice.observer;
    let mut lines = Vec::new();
    for f in faces {
        for p in &f.pieces {
            lines.push(
                p.sample(40)
                    .into_iter()
                    .map(|q| (q[0] + o[0], q[1] + o[1]))
                    .collect(),
            );
        }
    }
    LinesPlot {
        title: title.into(),
        x_label: format!("X [{unit}]"),
        y_label: format!("Y [{unit}]"),
        window: window([o[0], o[1]], slice.r_max),
        lines,
        outlines: strip_outlines([o[0], o[1]], &slice.strips, slice.r_max),
        color: RGBColor(0, 0, 0),
        dots: Vec::new(),
        line_label: String::new(),
    }
}
