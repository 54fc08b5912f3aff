//! Galaxy catalogs: the record and catalog types (with their units and cosmology), sky
//! coordinates, readers for the survey formats the paper uses or we validate on (and FITS binary
//! tables, [`fits`]), writers (CSV with a commented header, FITS binary tables), and the
//! statistics the `catalog` commands report.
//!
//! Units everywhere: angles in degrees, redshift dimensionless, distances and Cartesian positions
//! in Mpc (D = c z / H0, Euclidean), apparent magnitudes in the catalog's band, flux in
//! L_sun/Mpc^2 (f = 10^(0.4 (M_sun + 25 - m)) / (4 pi)).

pub mod coords;
pub mod fits;
pub mod photometric;
pub mod readers;
pub mod stats;
pub mod writers;

pub use coords::{Axes, Cosmology};
pub use readers::{Format, ReadOptions, read};
pub use stats::{BandRatio, LatitudeHistogram, Summary, ZoneOfAvoidance, band_profile};

use std::collections::BTreeMap;

/// Flag bit: the redshift was blue-shifted (z <= 0), so the galaxy has no Hubble distance.
pub const FLAG_NO_DISTANCE: u32 = 1;
/// Flag bit: RC3 redshift taken from the 21-cm velocity V21 (no optical cz).
pub const FLAG_Z_FROM_21CM: u32 = 2;

/// One galaxy (or random point) of a catalog.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Galaxy {
    /// Identifier from the source file (name or serial number).
    pub id: String,
    /// Equatorial J2000 right ascension and declination (deg).
    pub ra: f64,
    pub dec: f64,
    /// Galactic longitude and latitude (deg).
    pub l: f64,
    pub b: f64,
    /// Redshift (heliocentric where the catalog says so); `None` when the source has none.
    pub z: Option<f64>,
    /// Apparent magnitude in the catalog's band (`Catalog::band`), where known.
    pub mag: Option<f64>,
    /// Flux in L_sun/Mpc^2 from `mag` and the catalog's M_sun, where known.
    pub flux: Option<f64>,
    /// Cartesian position (Mpc) around the catalog's observer; `None` without a positive z.
    pub pos: Option<[f64; 3]>,
    /// Statistical weight (1 unless the source carries one).
    pub weight: f64,
    /// Source-specific integer (2dFGRS quality, survey flag, jackknife index), or 0.
    pub tag: i64,
    /// `FLAG_*` bits.
    pub flags: u32,
}

/// A catalog: galaxies plus everything needed to interpret their numbers.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Catalog {
    /// Where it came from (file path or generator name).
    pub source: String,
    /// Format name (`Format::name`).
    pub format: String,
    /// Band of `Galaxy::mag` (e.g. "bJ", "BT"), if the catalog has magnitudes.
    pub band: Option<String>,
    /// Absolute magnitude of the Sun in that band, used for fluxes (5.33 in bJ, the paper's).
    pub m_sun: f64,
    pub cosmology: Cosmology,
    /// Observer position (Mpc) for Cartesian positions, and their axes.
    pub observer: [f64; 3],
    pub axes: Axes,
    pub galaxies: Vec<Galaxy>,
    /// Lines read, and the rows left out with the reason for each count.
    pub report: ReadReport,
}

/// What reading a file did: lines seen, rows kept, and rows left out by reason.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ReadReport {
    /// Data lines seen (comments, headers and blank lines excluded).
    pub lines: usize,
    /// Rows kept in the catalog.
    pub rows: usize,
    /// Malformed rows skipped under `--skip-bad`, by reason.
    pub malformed: BTreeMap<String, usize>,
    /// Well-formed rows left out by a selection (e.g. blank redshift), by reason.
    pub excluded: BTreeMap<String, usize>,
}

impl ReadReport {
    /// Total rows not in the catalog (malformed plus excluded).
    pub fn rejected(&self) -> usize {
        self.malformed.values().sum::<usize>() + self.excluded.values().sum::<usize>()
    }
}

impl Catalog {
    /// An empty catalog with the paper's defaults (H0 = 62.3, M_sun = 5.33, observer at 0).
    pub fn new(source: &str, format: &str) -> Self {
        Catalog {
            source: source.into(),
            format: format.into(),
            band: None,
            m_sun: 5.33,
            cosmology: Cosmology::default(),
            observer: [0.0; 3],
            axes: Axes::Equatorial,
            galaxies: Vec::new(),
            report: ReadReport::default(),
        }
    }

    /// Builds a galaxy from its equatorial position, filling l, b, flux and position from the
    /// catalog's settings.
    ///
    /// ```
    /// use voronet::catalog::Catalog;
    /// let c = Catalog::new("hand", "csv"); // H0 = 62.3 Hubble law, M_sun = 5.33, observer at 0
    /// // The north galactic pole (IAU: RA 192.85948, Dec 27.12825) at z = 0.01.
    /// let g = c.make_galaxy("ngp".into(), 192.85948, 27.12825, Some(0.01), Some(15.65));
    /// assert!((g.b - 90.0).abs() < 1e-4, "{}", g.b);
    /// // Equatorial axes: the position is D (cos dec cos ra, cos dec sin ra, sin dec), D = c z / H0.
    /// let d = 299_792.458 * 0.01 / 62.3;
    /// let p = g.pos.unwrap();
    /// assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() / d - 1.0).abs() < 1e-14);
    /// assert!((p[2] / d - 27.12825f64.to_radians().sin()).abs() < 1e-14);
    /// assert!((g.flux.unwrap() - voronet::photometry::flux::flux_of_magnitude(15.65, 5.33)).abs() < 1e-9);
    /// // No redshift, no position.
    /// assert!(c.make_galaxy("x".into(), 10.0, 0.0, None, None).pos.is_none());
    /// ```
    pub fn make_galaxy(
        &self,
        id: String,
        ra: f64,
        dec: f64,
        z: Option<f64>,
        mag: Option<f64>,
    ) -> Galaxy {
        let (l, b) = coords::equatorial_to_galactic(ra, dec);
        let mut g = Galaxy {
            id,
            ra,
            dec,
            l,
            b,
            z,
            mag,
            flux: mag.map(|m| crate::photometry::flux::flux_of_magnitude(m, self.m_sun)),
            pos: None,
            weight: 1.0,
            tag: 0,
            flags: 0,
        };
        self.place(&mut g);
        g
    }

    /// (Re)computes a galaxy's Cartesian position from its z and the catalog's settings.
    pub fn place(&self, g: &mut Galaxy) {
        g.flags &= !FLAG_NO_DISTANCE;
        g.pos = match g.z {
            Some(z) if z > 0.0 => {
                let d = self.cosmology.distance_mpc(z);
                Some(match self.axes {
                    Axes::Equatorial => coords::cartesian(self.observer, g.ra, g.dec, d),
                    Axes::Galactic => coords::cartesian(self.observer, g.l, g.b, d),
                })
            }
            Some(_) => {
                g.flags |= FLAG_NO_DISTANCE;
                None
            }
            None => None,
        };
    }

    /// Changes cosmology, observer and axes, recomputing every position.
    pub fn set_geometry(&mut self, cosmology: Cosmology, observer: [f64; 3], axes: Axes) {
        self.cosmology = cosmology;
        self.observer = observer;
        self.axes = axes;
        let mut gs = std::mem::take(&mut self.galaxies);
        for g in &mut gs {
            self.place(g);
        }
        self.galaxies = gs;
    }

    /// Keeps only galaxies with z_min <= z <= z_max (galaxies without z are dropped when
    /// either bound is given); the dropped rows are counted in the report.
    pub fn select_z(&mut self, z_min: Option<f64>, z_max: Option<f64>) {
        if z_min.is_none() && z_max.is_none() {
            return;
        }
        let before = self.galaxies.len();
        self.galaxies.retain(|g| match g.z {
            Some(z) => z_min.is_none_or(|a| z >= a) && z_max.is_none_or(|b| z <= b),
            None => false,
        });
        let dropped = before - self.galaxies.len();
        if dropped > 0 {
            *self
                .report
                .excluded
                .entry("outside the requested z range".into())
                .or_default() += dropped;
        }
        self.report.rows = self.galaxies.len();
    }
}
