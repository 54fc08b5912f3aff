//! Two more figure kinds: a 3D view of line segments (the edges of a Voronoi network, the
//! paper's figure spigoli3d_sb) and a heat map of a scalar field on a plane with a colour bar
//! (the paper's cut of P(i,j,k), figure probability2d).

use super::{FONT, Plot};
use plotters::coord::Shift;
use plotters::prelude::*;

/// Segments in 3D seen in an oblique projection, inside a box drawn as a wire frame.
pub struct Edges3d {
    pub title: String,
    /// Axis label suffix, e.g. "Mpc".
    pub unit: String,
    /// The box: lower and upper corner.
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub segments: Vec<[[f64; 3]; 2]>,
    /// A note under the figure (parameters).
    pub note: String,
}

impl Plot for Edges3d {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (_, h) = root.dim_in_pixel();
        let (main, foot) = root.split_vertically(h.saturating_sub(28));
        foot.draw(&Text::new(
            self.note.as_str(),
            (10, 6),
            (FONT, 14).into_font().color(&BLACK.mix(0.8)),
        ))
        .map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&main)
            .caption(self.title.as_str(), (FONT, 20))
            .margin(20)
            .build_cartesian_3d(
                self.lo[0]..self.hi[0],
                self.lo[1]..self.hi[1],
                self.lo[2]..self.hi[2],
            )
            .map_err(|e| e.to_string())?;
        chart.with_projection(|mut p| {
            p.pitch = 0.45;
            p.yaw = 0.6;
            p.scale = 0.85;
            p.into_matrix()
        });
        let u = &self.unit;
        chart
            .configure_axes()
            .label_style((FONT, 13))
            .x_formatter(&|v| format!("{v:.0}"))
            .y_formatter(&|v| format!("{v:.0}"))
            .z_formatter(&|v| format!("{v:.0}"))
            .max_light_lines(0)
            .draw()
            .map_err(|e| e.to_string())?;
        // plotters' 3D axes are unlabelled: name them at the far ends of the axes.
        let (lo, hi) = (self.lo, self.hi);
        for (k, name) in ["X", "Y", "Z"].iter().enumerate() {
            let mut p = [lo[0], lo[1], lo[2]];
            p[k] = hi[k] + 0.08 * (hi[k] - lo[k]);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{name} [{u}]"),
                    (p[0], p[2], p[1]),
                    (FONT, 15),
                )))
                .map_err(|e| e.to_string())?;
        }
        // Box frame: the 12 edges of the cube, in grey. plotters' 3D order is (x, z-up, y):
        // our (x, y, z) maps to (x, z, y) so that z is vertical.
        let c = |i: usize| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        };
        let frame: Vec<[[f64; 3]; 2]> = (0..8)
            .flat_map(|i| {
                [1, 2, 4]
                    .into_iter()
                    .filter(move |b| i & b == 0)
                    .map(move |b| [c(i), c(i | b)])
            })
            .collect();
        let to3 = |p: [f64; 3]| (p[0], p[2], p[1]);
        chart
            .draw_series(
                frame
                    .iter()
                    .map(|s| PathElement::new(vec![to3(s[0]), to3(s[1])], BLACK.mix(0.25))),
            )
            .map_err(|e| e.to_string())?;
        chart
            .draw_series(self.segments.iter().map(|s| {
                PathElement::new(
                    vec![to3(s[0]), to3(s[1])],
                    ShapeStyle::from(super::PALETTE[0]).stroke_width(2),
                )
            }))
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

/// A scalar field sampled on a regular grid of a plane, drawn as coloured pixels with a colour
/// bar. `values[j * nx + i]` is the value at x_i, y_j (pixel centres).
pub struct Heatmap {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub bar_label: String,
    pub x: (f64, f64),
    pub y: (f64, f64),
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
    /// Colour scale limits (values outside are clamped).
    pub range: (f64, f64),
    /// A note under the figure (parameters).
    pub note: String,
}

/// A sequential colour map from white through blue to near black (monotone in lightness).
pub(crate) fn sequential(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (0.0, [255.0, 255.0, 255.0]),
        (0.35, [140.0, 190.0, 230.0]),
        (0.7, [30.0, 90.0, 180.0]),
        (1.0, [10.0, 20.0, 60.0]),
    ];
    let k = stops.iter().rposition(|s| s.0 <= t).unwrap_or(0).min(2);
    let (a, b) = (stops[k], stops[k + 1]);
    let f = (t - a.0) / (b.0 - a.0);
    let c = |i: usize| (a.1[i] + f * (b.1[i] - a.1[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

impl Plot for Heatmap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let (w, h) = root.dim_in_pixel();
        let (top, foot) = root.split_vertically(h.saturating_sub(28));
        foot.draw(&Text::new(
            self.note.as_str(),
            (10, 6),
            (FONT, 14).into_font().color(&BLACK.mix(0.8)),
        ))
        .map_err(|e| e.to_string())?;
        let (main, bar) = top.split_horizontally(w.saturating_sub(130));
        let mut chart = ChartBuilder::on(&main)
            .caption(self.title.as_str(), (FONT, 20))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(self.x.0..self.x.1, self.y.0..self.y.1)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(self.x_label.as_str())
            .y_desc(self.y_label.as_str())
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .draw()
            .map_err(|e| e.to_string())?;
        let (dx, dy) = (
            (self.x.1 - self.x.0) / self.nx as f64,
            (self.y.1 - self.y.0) / self.ny as f64,
        );
        let (v0, v1) = self.range;
        let norm = |v: f64| if v1 > v0 { (v - v0) / (v1 - v0) } else { 0.0 };
        chart
            .draw_series((0..self.nx * self.ny).map(|m| {
                let (i, j) = (m % self.nx, m / self.nx);
                let x = self.x.0 + i as f64 * dx;
                let y = self.y.0 + j as f64 * dy;
                Rectangle::new(
                    [(x, y), (x + dx, y + dy)],
                    sequential(norm(self.values[m])).filled(),
                )
            }))
            .map_err(|e| e.to_string())?;
        // Colour bar.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(45)
            .margin_bottom(65)
            .margin_right(25)
            .y_label_area_size(62)
            .build_cartesian_2d(0.0..1.0, v0..v1)
            .map_err(|e| e.to_string())?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_label_formatter(&|v| format!("{v:.1}"))
            .y_desc(self.bar_label.as_str())
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 14))
            .draw()
            .map_err(|e| e.to_string())?;
        let steps = 100;
        cb.draw_series((0..steps).map(|k| {
            let a = v0 + (v1 - v0) * k as f64 / steps as f64;
            let b = v0 + (v1 - v0) * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                sequential((k as f64 + 0.5) / steps as f64).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sequential_map_is_monotone_in_lightness() {
        // Lightness proxy: the channel sum must fall as t grows (a sequential map).
        let sum = |c: RGBColor| c.0 as u32 + c.1 as u32 + c.2 as u32;
        let mut last = u32::MAX;
        for k in 0..=100 {
            let s = sum(sequential(k as f64 / 100.0));
            assert!(s <= last, "t = {}: {s} > {last}", k as f64 / 100.0);
            last = s;
        }
        assert_eq!(sequential(0.0), RGBColor(255, 255, 255));
        assert_eq!(sequential(1.0), RGBColor(10, 20, 60));
    }
}
