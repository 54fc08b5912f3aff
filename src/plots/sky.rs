//! Sky figures: Hammer-Aitoff maps with a graticule (points and curves on the sphere), cone
//! diagrams (polar wedges of redshift against right ascension), and latitude histograms with
//! their isotropic expectations. They take plain points, so the same figures serve real
//! catalogs, simulated catalogs and analytic sphere sections alike.

use super::{FONT, PALETTE, Plot, Series, Style, XyPlot};
use crate::catalog::coords::{hammer_aitoff, wrap180};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// The chart type every sky figure draws on: plain f64 x/y plot coordinates.
type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A figure's drawing area and its note strip.
type Areas<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// Lines the note strip holds, and the pixel height of one line of its 13 px font.
const NOTE_LINES: u32 = 3;
const NOTE_LINE_PX: u32 = 16;

/// Splits a figure into the title strip, the drawing area and a note strip of up to
/// [`NOTE_LINES`] lines.
fn frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<Areas<DB>, String> {
    let (title_area, rest) = root.split_vertically(40);
    title_area
        .titled(title, (FONT, 20))
        .map_err(|e| e.to_string())?;
    let h_px = rest.dim_in_pixel().1;
    Ok(rest.split_vertically(h_px.saturating_sub(NOTE_LINES * NOTE_LINE_PX + 6)))
}

/// Writes the note under a figure, word-wrapped to the strip's width (a long note used to run
/// off the right edge); words past the last line are cut with an ellipsis.
fn draw_note<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    note: String,
) -> Result<(), String> {
    let font = (FONT, 13).into_font();
    let width = area.dim_in_pixel().0.saturating_sub(24);
    let fits = |s: &str| {
        area.estimate_text_size(s, &TextStyle::from(font.clone()))
            .map(|(w, _)| w <= width)
            .unwrap_or(true)
    };
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in note.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || fits(&candidate) {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    if lines.len() > NOTE_LINES as usize {
        lines.truncate(NOTE_LINES as usize);
        if let Some(last) = lines.last_mut() {
            last.push_str(" ...");
        }
    }
    for (k, l) in lines.into_iter().enumerate() {
        let y = 4 + k as i32 * NOTE_LINE_PX as i32;
        area.draw(&Text::new(l, (12, y), font.clone()))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Draws projected points (single pixels for size <= 1, else filled circles) with a legend
/// entry when `label` is not empty.
fn draw_points<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pts: Vec<(f64, f64)>,
    size: u32,
    color: RGBColor,
    label: &str,
) -> Result<(), String> {
    let a = if size <= 1 {
        chart
            .draw_series(pts.into_iter().map(|p| Pixel::new(p, color.filled())))
            .map_err(|e| e.to_string())?
    } else {
        chart
            .draw_series(
                pts.into_iter()
                    .map(|p| Circle::new(p, size, color.filled())),
            )
            .map_err(|e| e.to_string())?
    };
    if !label.is_empty() {
        a.label(label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
    }
    Ok(())
}

/// Draws the legend box at `pos`.
fn draw_legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    pos: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .label_font((FONT, 14))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(pos)
        .draw()
        .map_err(|e| e.to_string())
}

/// A set of points on the sphere, (lon, lat) in degrees.
#[derive(Debug, Clone)]
pub struct SkyPoints {
    pub label: String,
    pub lon_lat: Vec<(f64, f64)>,
    pub color: RGBColor,
    /// Marker radius in pixels (1 draws single pixels).
    pub size: u32,
}

/// A polyline on the sphere, (lon, lat) in degrees; broken where it crosses the map's seam.
#[derive(Debug, Clone)]
pub struct SkyCurve {
    pub label: String,
    pub lon_lat: Vec<(f64, f64)>,
    pub color: RGBColor,
}

/// A full-sky Hammer-Aitoff map.
#[derive(Debug, Clone)]
pub struct SkyMap {
    pub title: String,
    /// Names of the coordinates, e.g. ("l", "b") or ("RA", "Dec").
    pub lon_name: String,
    pub lat_name: String,
    /// Longitude at the map's centre (deg).
    pub center_lon: f64,
    /// Astronomical convention: longitude grows to the left (true by default).
    pub lon_increases_left: bool,
    /// Graticule spacing in longitude and latitude (deg).
    pub graticule: (f64, f64),
    pub points: Vec<SkyPoints>,
    pub curves: Vec<SkyCurve>,
    /// Draw the curves after (over) the points; by default points go over curves.
    pub curves_over_points: bool,
    /// A line of text under the map (sample, cuts, projection).
    pub note: String,
}

impl SkyMap {
    /// An empty map in galactic coordinates centred on l = 0, graticule every 60 x 30 deg.
    pub fn galactic(title: &str) -> Self {
        SkyMap {
            title: title.into(),
            lon_name: "l".into(),
            lat_name: "b".into(),
            center_lon: 0.0,
            lon_increases_left: true,
            graticule: (60.0, 30.0),
            points: Vec::new(),
            curves: Vec::new(),
            curves_over_points: false,
            note: String::new(),
        }
    }

    /// Projected plot coordinates of (lon, lat).
    pub fn project(&self, lon: f64, lat: f64) -> (f64, f64) {
        let (x, y) = hammer_aitoff(lon - self.center_lon, lat);
        (if self.lon_increases_left { -x } else { x }, y)
    }

    /// Splits a polyline into projected runs that do not jump across the seam.
    fn runs(&self, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
        let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut cur: Vec<(f64, f64)> = Vec::new();
        let mut prev_l: Option<f64> = None;
        for &(lon, lat) in pts {
            let l = wrap180(lon - self.center_lon);
            if let Some(p) = prev_l
                && (l - p).abs() > 180.0
                && !cur.is_empty()
            {
                out.push(std::mem::take(&mut cur));
            }
            prev_l = Some(l);
            cur.push(self.project(lon, lat));
        }
        if cur.len() > 1 {
            out.push(cur);
        }
        out
    }

    fn draw_map<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let s2 = std::f64::consts::SQRT_2;
        let (map_area, note_area) = frame(root, &self.title)?;
        let mut chart = ChartBuilder::on(&map_area)
            .margin(10)
            .build_cartesian_2d(-2.0 * s2 * 1.04..2.0 * s2 * 1.04, -s2 * 1.06..s2 * 1.06)
            .map_err(|e| e.to_string())?;
        let grid = RGBColor(170, 170, 170);
        // Graticule: meridians and parallels, then the boundary (the meridian at +-180).
        let (dl, db) = self.graticule;
        let mut k = 0.0;
        while k < 360.0 - 1e-9 {
            let lon = self.center_lon + 180.0 + k;
            if k > 0.0 {
                let m: Vec<(f64, f64)> = (-90..=90).map(|b| (lon, b as f64)).collect();
                for run in self.runs(&m) {
                    chart
                        .draw_series(LineSeries::new(run, grid.stroke_width(1)))
                        .map_err(|e| e.to_string())?;
                }
            }
            k += dl;
        }
        let mut lat = -90.0 + db;
        while lat < 90.0 - 1e-9 {
            // Sampled every 4 deg: short segments of near-horizontal lines rasterise dotted.
            let p: Vec<(f64, f64)> = (0..=90)
                .map(|i| (self.center_lon - 180.0 + i as f64 * 3.999_999, lat))
                .collect();
            for run in self.runs(&p) {
                chart
                    .draw_series(LineSeries::new(run, grid.stroke_width(1)))
                    .map_err(|e| e.to_string())?;
            }
            lat += db;
        }
        let boundary: Vec<(f64, f64)> = (0..=720)
            .map(|i| {
                let t = i as f64 / 720.0 * std::f64::consts::TAU;
                (2.0 * s2 * t.cos(), s2 * t.sin())
            })
            .collect();
        chart
            .draw_series(LineSeries::new(boundary, BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        // Curves, then points (or the reverse), each with a legend entry.
        for pass in 0..2 {
            if (pass == 0) != self.curves_over_points {
                for c in &self.curves {
                    let color = c.color;
                    let mut first = true;
                    for run in self.runs(&c.lon_lat) {
                        let a = chart
                            .draw_series(LineSeries::new(run, color.stroke_width(1)))
                            .map_err(|e| e.to_string())?;
                        if first && !c.label.is_empty() {
                            a.label(c.label.as_str()).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                            });
                        }
                        first = false;
                    }
                }
            } else {
                for set in &self.points {
                    let pts = set
                        .lon_lat
                        .iter()
                        .map(|&(l, b)| self.project(l, b))
                        .collect();
                    draw_points(&mut chart, pts, set.size, set.color, &set.label)?;
                }
            }
        }
        // Labels: longitudes along the equator, latitudes along the left edge.
        let style = (FONT, 14).into_font().color(&BLACK);
        let mut k = dl;
        while k < 360.0 - 1e-9 {
            let lon = self.center_lon + k - 180.0;
            let (x, y) = self.project(lon, 0.0);
            let text = format!("{}°", (lon.rem_euclid(360.0)).round() as i64);
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (x + 0.03, y - 0.04),
                    style.clone(),
                )))
                .map_err(|e| e.to_string())?;
            k += dl;
        }
        let mut lat = -90.0 + db;
        while lat < 90.0 - 1e-9 {
            if lat.abs() > 1e-9 {
                let edge = self.center_lon
                    + if self.lon_increases_left {
                        179.999
                    } else {
                        -179.999
                    };
                let (x, y) = self.project(edge, lat);
                let text = format!("{} {:+}°", self.lat_name, lat.round() as i64);
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x - 0.45, y + 0.05),
                        style.clone(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            lat += db;
        }
        if !self.points.is_empty() || !self.curves.is_empty() {
            draw_legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        let dir = if self.lon_increases_left {
            "left"
        } else {
            "right"
        };
        let note = format!(
            "Hammer-Aitoff equal-area projection; {} increases to the {dir}, {} = 0 at the centre line; graticule {}° x {}°. {}",
            self.lon_name, self.lat_name, self.graticule.0, self.graticule.1, self.note
        );
        draw_note(&note_area, note)?;
        Ok(())
    }
}

impl Plot for SkyMap {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.draw_map(root)
    }
}

/// A set of points of a cone diagram: (RA in deg, z).
#[derive(Debug, Clone)]
pub struct ConePoints {
    pub label: String,
    pub ra_z: Vec<(f64, f64)>,
    pub color: RGBColor,
    pub size: u32,
}

/// A cone diagram: points at polar angle RA and radius z inside a wedge [ra_min, ra_max] x
/// [0, z_max]; RA grows counter-clockwise (to the left at the top), the wedge's middle points up.
/// A span of 360 deg draws the full disc.
#[derive(Debug, Clone)]
pub struct ConeDiagram {
    pub title: String,
    pub ra_min: f64,
    /// May be below `ra_min` for a wedge across RA = 0 (e.g. 330 -> 30).
    pub ra_max: f64,
    pub z_max: f64,
    pub points: Vec<ConePoints>,
    /// A line of text under the diagram (slice, cuts, counts).
    pub note: String,
}

impl ConeDiagram {
    /// The wedge's span in degrees, in (0, 360].
    pub fn span(&self) -> f64 {
        let s = (self.ra_max - self.ra_min).rem_euclid(360.0);
        if s == 0.0 { 360.0 } else { s }
    }

    fn center(&self) -> f64 {
        self.ra_min + self.span() / 2.0
    }

    /// Whether RA lies in the wedge.
    pub fn contains_ra(&self, ra: f64) -> bool {
        (ra - self.ra_min).rem_euclid(360.0) <= self.span()
    }

    /// Plot coordinates of (RA, z).
    pub fn project(&self, ra: f64, z: f64) -> (f64, f64) {
        let phi = (90.0 + wrap180(ra - self.center())).to_radians();
        (z * phi.cos(), z * phi.sin())
    }

    /// Data bounds ((x0, x1), (y0, y1)) of the wedge.
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let mut pts = vec![(0.0, 0.0)];
        let n = 180;
        for i in 0..=n {
            let ra = self.ra_min + self.span() * i as f64 / n as f64;
            pts.push(self.project(ra, self.z_max));
        }
        let (mut x0, mut x1, mut y0, mut y1) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for (x, y) in pts {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        let pad = 0.08 * self.z_max;
        ((x0 - pad, x1 + pad), (y0 - pad, y1 + pad))
    }

    /// A pixel size with the wedge's aspect ratio, `width` wide (height within 300-1400 px).
    pub fn size_for_width(&self, width: u32) -> (u32, u32) {
        let ((x0, x1), (y0, y1)) = self.bounds();
        let h = (width as f64 - 20.0) * (y1 - y0) / (x1 - x0) + 90.0;
        (width, h.clamp(300.0, 1400.0) as u32)
    }

    /// Tick spacing for z: 1, 2 or 5 times a power of ten giving 3-8 rings.
    fn z_step(&self) -> f64 {
        let raw = self.z_max / 5.0;
        let p = 10f64.powf(raw.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|m| m * p)
            .find(|s| self.z_max / s <= 8.0)
            .unwrap_or(10.0 * p)
    }
}

impl Plot for ConeDiagram {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if !(self.z_max > 0.0 && self.z_max.is_finite()) {
            return Err(format!("cone diagram needs z_max > 0, got {}", self.z_max));
        }
        let (area, note_area) = frame(root, &self.title)?;
        let ((x0, x1), (y0, y1)) = self.bounds();
        let mut chart = ChartBuilder::on(&area)
            .margin(10)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| e.to_string())?;
        let grid = RGBColor(170, 170, 170);
        let full = self.span() >= 360.0 - 1e-9;
        let arc = |z: f64| -> Vec<(f64, f64)> {
            let n = (self.span() * 2.0).ceil() as usize;
            (0..=n)
                .map(|i| self.project(self.ra_min + self.span() * i as f64 / n as f64, z))
                .collect()
        };
        // Rings of constant z with labels.
        let step = self.z_step();
        let style = (FONT, 14).into_font().color(&BLACK);
        let mut z = step;
        while z <= self.z_max * (1.0 + 1e-9) {
            let color = if (z - self.z_max).abs() < 1e-12 {
                BLACK
            } else {
                grid
            };
            chart
                .draw_series(LineSeries::new(arc(z), color.stroke_width(1)))
                .map_err(|e| e.to_string())?;
            let (x, y) = self.project(self.ra_min, z);
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("z={}", trim_float(z)),
                    (x, y),
                    style.clone(),
                )))
                .map_err(|e| e.to_string())?;
            z += step;
        }
        chart
            .draw_series(LineSeries::new(arc(self.z_max), BLACK.stroke_width(2)))
            .map_err(|e| e.to_string())?;
        // Radial lines: the wedge's edges and RA ticks.
        let ra_step = if self.span() > 120.0 {
            30.0
        } else if self.span() > 40.0 {
            15.0
        } else {
            5.0
        };
        let first = (self.ra_min / ra_step).ceil() * ra_step;
        let mut ra = first;
        while ra <= self.ra_min + self.span() + 1e-9 {
            let line = vec![(0.0, 0.0), self.project(ra, self.z_max)];
            chart
                .draw_series(LineSeries::new(line, grid.stroke_width(1)))
                .map_err(|e| e.to_string())?;
            let (x, y) = self.project(ra, self.z_max * 1.04);
            if !(full && (ra - first - 360.0).abs() < 1e-9) {
                chart
                    .draw_series(std::iter::once(Text::new(
                        format!("{}°", ra.rem_euclid(360.0).round() as i64),
                        (x, y),
                        style.clone(),
                    )))
                    .map_err(|e| e.to_string())?;
            }
            ra += ra_step;
        }
        if !full {
            for edge in [self.ra_min, self.ra_min + self.span()] {
                let line = vec![(0.0, 0.0), self.project(edge, self.z_max)];
                chart
                    .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
            }
        }
        for set in &self.points {
            let pts = set
                .ra_z
                .iter()
                .filter(|&&(ra, z)| self.contains_ra(ra) && (0.0..=self.z_max).contains(&z))
                .map(|&(ra, z)| self.project(ra, z))
                .collect();
            draw_points(&mut chart, pts, set.size, set.color, &set.label)?;
        }
        if !self.points.is_empty() {
            draw_legend(&mut chart, SeriesLabelPosition::LowerRight)?;
        }
        let note = format!(
            "Polar angle: RA (deg, J2000, growing counter-clockwise); radius: redshift z. {}",
            self.note
        );
        draw_note(&note_area, note)?;
        Ok(())
    }
}

fn trim_float(v: f64) -> String {
    let s = format!("{v:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// A latitude histogram figure (the paper's Fig. "teta"): observed counts per strip as a step
/// line with sqrt(N) error bars, and each expectation as a line through the strip centres.
pub(crate) fn latitude_plot(
    title: &str,
    edges: &[f64],
    counts: &[usize],
    expectations: &[(&str, &[f64])],
    band_marks: &[(f64, String)],
) -> XyPlot {
    let mut p = XyPlot::new(title, "galactic latitude b [deg]", "galaxies per strip");
    let mut steps: Vec<(f64, f64)> = edges
        .iter()
        .zip(counts)
        .map(|(&e, &c)| (e, c as f64))
        .collect();
    if let (Some(&last), Some(&c)) = (edges.last(), counts.last()) {
        steps.push((last, c as f64));
    }
    p.series
        .push(Series::new("observed", steps, Style::Step, PALETTE[0]));
    let centres: Vec<f64> = edges.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    p.series.push(Series {
        label: String::new(),
        points: centres
            .iter()
            .zip(counts)
            .map(|(&x, &c)| (x, c as f64, (c as f64).sqrt()))
            .collect(),
        style: Style::ErrorBars,
        color: PALETTE[0],
    });
    for (i, (label, e)) in expectations.iter().enumerate() {
        let style = if i == 0 { Style::Line } else { Style::Dashed };
        p.series.push(Series::new(
            label,
            centres.iter().cloned().zip(e.iter().cloned()),
            style,
            PALETTE[(i + 1) % PALETTE.len()],
        ));
    }
    p.vlines = band_marks.to_vec();
    p.x_range = Some((-90.0, 90.0));
    p
}

/// The Hammer-Aitoff map of a catalog in galactic (or equatorial) coordinates.
pub fn catalog_map(cat: &crate::catalog::Catalog, title: &str, galactic: bool) -> SkyMap {
    let mut m = SkyMap::galactic(title);
    if !galactic {
        m.lon_name = "RA".into();
        m.lat_name = "Dec".into();
        m.center_lon = 180.0;
    }
    let pts: Vec<(f64, f64)> = cat
        .galaxies
        .iter()
        .map(|g| if galactic { (g.l, g.b) } else { (g.ra, g.dec) })
        .collect();
    let size = if pts.len() > 30_000 { 1 } else { 2 };
    m.points.push(SkyPoints {
        label: format!("{} galaxies", pts.len()),
        lon_lat: pts,
        color: PALETTE[0],
        size,
    });
    m
}

/// The cone diagram of a catalog's galaxies with dec_min <= Dec <= dec_max inside the wedge.
pub fn catalog_cone(
    cat: &crate::catalog::Catalog,
    title: &str,
    ra: (f64, f64),
    dec: (f64, f64),
    z_max: f64,
) -> ConeDiagram {
    let mut c = ConeDiagram {
        title: title.into(),
        ra_min: ra.0,
        ra_max: ra.1,
        z_max,
        points: Vec::new(),
        note: String::new(),
    };
    let pts: Vec<(f64, f64)> = cat
        .galaxies
        .iter()
        .filter(|g| g.dec >= dec.0 && g.dec <= dec.1)
        .filter_map(|g| g.z.map(|z| (g.ra, z)))
        .filter(|&(r, z)| c.contains_ra(r) && (0.0..=z_max).contains(&z))
        .collect();
    c.note = format!("{} <= Dec <= {} deg, 0 <= z <= {z_max}.", dec.0, dec.1);
    let size = if pts.len() > 20_000 { 1 } else { 2 };
    c.points.push(ConePoints {
        label: format!("{} galaxies", pts.len()),
        ra_z: pts,
        color: PALETTE[0],
        size,
    });
    c
}

/// The latitude figure of a [`LatitudeHistogram`](crate::catalog::LatitudeHistogram): the
/// paper's N_i = M dOmega_i and the high-latitude-normalised isotropic law, with marks at
/// +-`b_cut` (the Zone-of-Avoidance band measured).
pub fn catalog_latitude(h: &crate::catalog::LatitudeHistogram, title: &str, b_cut: f64) -> XyPlot {
    let paper = format!(
        "paper: N_i = M dOmega_i, M = max F / max dOmega = {:.0}",
        h.paper_m
    );
    let iso = format!("isotropic, normalised on |b| >= {} deg", h.norm_abs_b);
    latitude_plot(
        title,
        &h.edges,
        &h.counts,
        &[
            (paper.as_str(), &h.expected_paper),
            (iso.as_str(), &h.expected_high_lat),
        ],
        &[
            (-b_cut, format!("|b| = {b_cut} deg")),
            (b_cut, String::new()),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("voronet-sky-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn sky_map_projects_with_astronomical_orientation() {
        let m = SkyMap::galactic("t");
        // l = 90 lies left of centre (negative x) with longitude growing to the left.
        let (x, y) = m.project(90.0, 0.0);
        assert!(x < 0.0 && y.abs() < 1e-12);
        let (x, _) = m.project(270.0, 0.0);
        assert!(x > 0.0);
        // A curve crossing the seam at l = 180 is split in two runs.
        let c: Vec<(f64, f64)> = (170..=190).map(|l| (l as f64, 10.0)).collect();
        assert_eq!(m.runs(&c).len(), 2);
    }

    #[test]
    fn sky_map_and_cone_render() {
        let d = tmp("render");
        let mut m = SkyMap::galactic("test map");
        m.points.push(SkyPoints {
            label: "pts".into(),
            lon_lat: (0..500)
                .map(|i| (i as f64 * 0.72, (i as f64 * 0.36) - 90.0))
                .collect(),
            color: PALETTE[0],
            size: 2,
        });
        m.curves.push(SkyCurve {
            label: "circle".into(),
            lon_lat: (0..=360).map(|l| (l as f64, 45.0)).collect(),
            color: PALETTE[1],
        });
        let f = crate::plots::save(&m, &d.join("map"), 800, 480).unwrap();
        assert!(std::fs::metadata(&f[0]).unwrap().len() > 5000);
        let c = ConeDiagram {
            title: "test cone".into(),
            ra_min: 330.0,
            ra_max: 30.0,
            z_max: 0.2,
            points: vec![ConePoints {
                label: "g".into(),
                ra_z: (0..300)
                    .map(|i| ((330.0 + i as f64 * 0.2) % 360.0, i as f64 / 1500.0))
                    .collect(),
                color: PALETTE[0],
                size: 2,
            }],
            note: String::new(),
        };
        assert!((c.span() - 60.0).abs() < 1e-12);
        assert!(c.contains_ra(359.0) && c.contains_ra(10.0) && !c.contains_ra(100.0));
        let (w, h) = c.size_for_width(800);
        let f = crate::plots::save(&c, &d.join("cone"), w, h).unwrap();
        assert!(std::fs::metadata(&f[0]).unwrap().len() > 5000);
        if std::env::var_os("VORONET_KEEP_PLOTS").is_none() {
            std::fs::remove_dir_all(&d).unwrap();
        }
    }
}
