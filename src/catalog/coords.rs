//! Sky coordinates: equatorial J2000 <-> galactic, redshift -> Euclidean distance -> Cartesian,
//! the Hammer-Aitoff equal-area projection and its inverse, and sexagesimal parsing.
//!
//! The galactic rotation is built, as astropy builds its `FK5(J2000) -> Galactic` transform, from
//! the north galactic pole at (RA, Dec) = (192.8594812065348, 27.12825118085622) deg and the
//! galactic longitude of the north celestial pole, 122.9319185680026 deg (the IAU 1958 system
//! carried to J2000; the Hipparcos volume 1 section 1.5.3 matrix to 10 digits). Input positions are
//! taken as FK5 J2000; ICRS differs from it by the ~20 mas frame bias, negligible for galaxies.

use nalgebra::{Rotation3, Vector3};

/// RA of the north galactic pole, J2000 (deg), astropy's `Galactic._ngp_J2000`.
pub const NGP_RA_DEG: f64 = 192.859_481_206_534_8;
/// Dec of the north galactic pole, J2000 (deg).
pub const NGP_DEC_DEG: f64 = 27.128_251_180_856_22;
/// Galactic longitude of the north celestial pole (deg), astropy's `Galactic._lon0_J2000`.
pub const NCP_L_DEG: f64 = 122.931_918_568_002_6;

/// A 3x3 rotation matrix, rows first.
pub type Mat3 = [[f64; 3]; 3];

/// The matrix taking equatorial J2000 unit vectors to galactic unit vectors.
pub fn equatorial_to_galactic_matrix() -> Mat3 {
    let m = rotation();
    [0, 1, 2].map(|i| [0, 1, 2].map(|j| m[(i, j)]))
}

/// R = Rz(180 deg - l_NCP) Ry(90 deg - dec_NGP) Rz(ra_NGP), the composition astropy uses, with
/// the axis rotations of a change of frame (angle -a in nalgebra's active convention).
fn rotation() -> &'static Rotation3<f64> {
    static M: std::sync::OnceLock<Rotation3<f64>> = std::sync::OnceLock::new();
    M.get_or_init(|| {
        let rz = |a: f64| Rotation3::from_axis_angle(&Vector3::z_axis(), -a.to_radians());
        let ry = |a: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), -a.to_radians());
        rz(180.0 - NCP_L_DEG) * ry(90.0 - NGP_DEC_DEG) * rz(NGP_RA_DEG)
    })
}

fn apply(v: [f64; 3]) -> [f64; 3] {
    (rotation() * Vector3::from(v)).into()
}

fn apply_t(v: [f64; 3]) -> [f64; 3] {
    (rotation().inverse() * Vector3::from(v)).into()
}

/// Unit vector of longitude/latitude in degrees (x toward lon 0, z toward lat +90).
pub fn unit_vector(lon_deg: f64, lat_deg: f64) -> [f64; 3] {
    let (sl, cl) = lon_deg.to_radians().sin_cos();
    let (sb, cb) = lat_deg.to_radians().sin_cos();
    [cb * cl, cb * sl, sb]
}

/// Longitude in [0, 360) and latitude in [-90, 90] (deg) of a non-zero vector.
pub fn lon_lat(v: [f64; 3]) -> (f64, f64) {
    let r = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let lat = (v[2] / r).clamp(-1.0, 1.0).asin().to_degrees();
    let mut lon = v[1].atan2(v[0]).to_degrees();
    if lon < 0.0 {
        lon += 360.0;
    }
    if lon >= 360.0 {
        lon -= 360.0;
    }
    (lon, lat)
}

/// Equatorial J2000 (RA, Dec) in degrees to galactic (l, b) in degrees, l in [0, 360).
///
/// ```
/// use voronet::catalog::coords::{equatorial_to_galactic, galactic_to_equatorial};
/// // The galactic centre (IAU J2000: RA 266.40499, Dec -28.93617) is at l = b = 0 to the
/// // 1e-5 deg of the quoted coordinates; the north galactic pole is at b = 90.
/// let (l, b) = equatorial_to_galactic(266.40499, -28.93617);
/// assert!((l.min(360.0 - l)).abs() < 1e-4 && b.abs() < 1e-4);
/// let (_, b) = equatorial_to_galactic(192.85948, 27.12825);
/// assert!((b - 90.0).abs() < 1e-4);
/// // The two directions are inverse rotations: a round trip returns the input to 1e-12 deg.
/// let (l, b) = equatorial_to_galactic(10.0, -45.0);
/// let (ra, dec) = galactic_to_equatorial(l, b);
/// assert!((ra - 10.0).abs() < 1e-12 && (dec + 45.0).abs() < 1e-12);
/// ```
pub fn equatorial_to_galactic(ra_deg: f64, dec_deg: f64) -> (f64, f64) {
    lon_lat(apply(unit_vector(ra_deg, dec_deg)))
}

/// Galactic (l, b) in degrees to equatorial J2000 (RA, Dec) in degrees, RA in [0, 360).
pub fn galactic_to_equatorial(l_deg: f64, b_deg: f64) -> (f64, f64) {
    lon_lat(apply_t(unit_vector(l_deg, b_deg)))
}

/// Redshift-distance law (H0, c, Hubble law or flat Lambda-CDM): the crate's one type.
pub use crate::cosmology::Cosmology;

/// Which axes Cartesian positions use: equatorial (x to RA 0, z to the celestial pole) or
/// galactic (x to the galactic centre, z to the north galactic pole).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub enum Axes {
    #[default]
    Equatorial,
    Galactic,
}

/// Cartesian position (Mpc) of a galaxy at `d_mpc` in direction (lon, lat), seen from `observer`.
///
/// ```
/// use voronet::catalog::coords::{cartesian, lon_lat};
/// // 100 Mpc toward (lon 90, lat 0) from an observer at (1, 2, 3) is the +y axis.
/// let p = cartesian([1.0, 2.0, 3.0], 90.0, 0.0, 100.0);
/// assert!((p[0] - 1.0).abs() < 1e-12 && (p[1] - 102.0).abs() < 1e-12 && (p[2] - 3.0).abs() < 1e-12);
/// let (lon, lat) = lon_lat([p[0] - 1.0, p[1] - 2.0, p[2] - 3.0]);
/// assert!((lon - 90.0).abs() < 1e-12 && lat.abs() < 1e-12);
/// ```
pub fn cartesian(observer: [f64; 3], lon_deg: f64, lat_deg: f64, d_mpc: f64) -> [f64; 3] {
    let u = unit_vector(lon_deg, lat_deg);
    [0, 1, 2].map(|i| observer[i] + d_mpc * u[i])
}

/// Wraps a longitude into (-180, 180] degrees.
pub fn wrap180(lon_deg: f64) -> f64 {
    let mut l = lon_deg.rem_euclid(360.0);
    if l > 180.0 {
        l -= 360.0;
    }
    l
}

/// Hammer-Aitoff (Hammer) equal-area projection of (lon, lat) in degrees, centred on lon = 0:
/// x = 2 sqrt2 cos(b) sin(l/2) / w, y = sqrt2 sin(b) / w, w = sqrt(1 + cos(b) cos(l/2)),
/// with l wrapped into (-180, 180]. The whole sphere maps inside the ellipse x^2/8 + y^2/2 = 1.
///
/// ```
/// use voronet::catalog::coords::{hammer_aitoff, hammer_aitoff_inverse};
/// let s2 = std::f64::consts::SQRT_2;
/// // The centre, the poles and the edge of the ellipse (l = 180 deg on the equator).
/// assert_eq!(hammer_aitoff(0.0, 0.0), (0.0, 0.0));
/// assert!((hammer_aitoff(0.0, 90.0).1 - s2).abs() < 1e-15);
/// assert!((hammer_aitoff(180.0, 0.0).0 - 2.0 * s2).abs() < 1e-15);
/// // The inverse returns the direction, and None outside x^2/8 + y^2/2 <= 1.
/// let (x, y) = hammer_aitoff(-120.0, 35.0);
/// let (l, b) = hammer_aitoff_inverse(x, y).unwrap();
/// assert!((l + 120.0).abs() < 1e-12 && (b - 35.0).abs() < 1e-12);
/// assert!(hammer_aitoff_inverse(3.0, 0.0).is_none());
/// ```
pub fn hammer_aitoff(lon_deg: f64, lat_deg: f64) -> (f64, f64) {
    let l = wrap180(lon_deg).to_radians();
    let b = lat_deg.to_radians();
    let w = (1.0 + b.cos() * (l / 2.0).cos()).sqrt();
    let s2 = std::f64::consts::SQRT_2;
    (2.0 * s2 * b.cos() * (l / 2.0).sin() / w, s2 * b.sin() / w)
}

/// Inverse Hammer-Aitoff: (lon in (-180, 180], lat) in degrees, or `None` outside the ellipse
/// x^2/8 + y^2/2 <= 1.
pub fn hammer_aitoff_inverse(x: f64, y: f64) -> Option<(f64, f64)> {
    let e = x * x / 8.0 + y * y / 2.0;
    if e.is_nan() || e > 1.0 + 1e-12 {
        return None;
    }
    let zz = (1.0 - x * x / 16.0 - y * y / 4.0).max(0.0);
    let z = zz.sqrt();
    let lon = 2.0 * (z * x).atan2(2.0 * (2.0 * zz - 1.0));
    let lat = (z * y).clamp(-1.0, 1.0).asin();
    Some((lon.to_degrees(), lat.to_degrees()))
}

/// Parses sexagesimal hours/degrees from separate fields (`"-00" "30" "00.5"` keeps the sign of
/// the first field, including minus zero). Returns the value in units of the first field.
pub fn sexagesimal(a: &str, b: &str, c: &str) -> Option<f64> {
    let a = a.trim();
    let neg = a.starts_with('-');
    let d: f64 = a.trim_start_matches(['+', '-']).parse().ok()?;
    let m: f64 = if b.trim().is_empty() {
        0.0
    } else {
        b.trim().parse().ok()?
    };
    let s: f64 = if c.trim().is_empty() {
        0.0
    } else {
        c.trim().parse().ok()?
    };
    if !(d.is_finite() && (0.0..60.0).contains(&m) && (0.0..60.0).contains(&s)) || d < 0.0 {
        return None;
    }
    let v = d + m / 60.0 + s / 3600.0;
    Some(if neg { -v } else { v })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Reference values computed once with astropy 8.0.3:
    /// `SkyCoord(ra, dec, frame=FK5(equinox='J2000')).galactic` -> (ra, dec, l, b) in degrees.
    const ASTROPY_EQ_TO_GAL: [(f64, f64, f64, f64); 10] = [
        (0.0, 0.0, 96.3372696081, -60.1885517310),
        (10.68471, 41.26875, 121.1743210331, -21.5733099872),
        (
            192.8594812065348,
            27.12825118085622,
            75.9637565321,
            90.0000000000,
        ),
        (266.40499, -28.93617, 359.9999992088, 0.0000059089),
        (359.9, -89.5, 303.0584645011, -27.6154588563),
        (123.456, 78.9, 135.0064974519, 30.5126875279),
        (201.36565, -43.01871, 309.5164036173, 19.4176111752),
        (45.0, -60.0, 278.2085146561, -50.5059318910),
        (300.0, 10.0, 49.8860176161, -10.3189895304),
        (180.0, 0.0, 276.3372696081, 60.1885517310),
    ];

    /// astropy 8.0.3: `SkyCoord(l, b, frame='galactic').transform_to(FK5(equinox='J2000'))`.
    const ASTROPY_GAL_TO_EQ: [(f64, f64, f64, f64); 4] = [
        (0.0, 0.0, 266.4049962340, -28.9361724034),
        (90.0, 30.0, 269.2994160121, 61.0328472047),
        (250.0, -45.0, 65.2298945150, -44.5682481471),
        (0.0, 90.0, 192.8594812065, 27.1282511809),
    ];

    /// Angular separation in degrees (haversine-safe via vectors).
    fn sep(a: (f64, f64), b: (f64, f64)) -> f64 {
        let (u, v) = (unit_vector(a.0, a.1), unit_vector(b.0, b.1));
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        let s = (cross[0].powi(2) + cross[1].powi(2) + cross[2].powi(2)).sqrt();
        let c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        s.atan2(c).to_degrees()
    }

    #[test]
    fn equatorial_to_galactic_matches_astropy() {
        // Tolerance 1e-6 deg (the issue's requirement); astropy values are printed to 1e-10 deg.
        for (ra, dec, l, b) in ASTROPY_EQ_TO_GAL {
            let (gl, gb) = equatorial_to_galactic(ra, dec);
            assert!(
                sep((gl, gb), (l, b)) < 1e-6,
                "({ra},{dec}) -> ({gl},{gb}) vs astropy ({l},{b})"
            );
            assert!((gb - b).abs() < 1e-6, "b of ({ra},{dec})");
            // Longitude is undefined at the pole; elsewhere compare it directly (mod 360).
            if b.abs() < 89.9 {
                let dl = wrap180(gl - l).abs();
                assert!(dl < 1e-6, "l of ({ra},{dec}): {gl} vs {l}");
            }
        }
    }

    #[test]
    fn galactic_to_equatorial_matches_astropy() {
        for (l, b, ra, dec) in ASTROPY_GAL_TO_EQ {
            let (r, d) = galactic_to_equatorial(l, b);
            assert!(sep((r, d), (ra, dec)) < 1e-6, "({l},{b}) -> ({r},{d})");
        }
    }

    #[test]
    fn round_trips_to_1e9_degree() {
        // Rotation and its transpose: round trip limited by floating point (~1e-12 deg); 1e-9.
        for i in 0..200 {
            let ra = (i as f64 * 37.77) % 360.0;
            let dec = -89.0 + (i as f64 * 13.3) % 178.0;
            let (l, b) = equatorial_to_galactic(ra, dec);
            let (r2, d2) = galactic_to_equatorial(l, b);
            assert!(
                sep((ra, dec), (r2, d2)) < 1e-9,
                "round trip of ({ra},{dec})"
            );
        }
    }

    #[test]
    fn matrix_is_orthonormal() {
        let m = equatorial_to_galactic_matrix();
        for i in 0..3 {
            for j in 0..3 {
                let d: f64 = (0..3).map(|k| m[i][k] * m[j][k]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((d - want).abs() < 1e-14, "M M^T [{i}][{j}] = {d}");
            }
        }
        // Hipparcos vol. 1 eq. 1.5.11, first row (-0.0548755604, -0.8734370902, -0.4838350155),
        // defined on ICRS: ours (astropy's FK5 J2000 angles) differs by the FK5-ICRS frame
        // bias, measured 2.1e-8 in element [0][0] (4 mas); 1e-7 (20 mas) bounds the bias.
        let hip = [-0.054_875_560_4, -0.873_437_090_2, -0.483_835_015_5];
        for k in 0..3 {
            assert!(
                (m[0][k] - hip[k]).abs() < 1e-7,
                "row 0 col {k}: {}",
                m[0][k]
            );
        }
    }

    #[test]
    fn hammer_aitoff_known_values_boundary_and_inverse() {
        let s2 = std::f64::consts::SQRT_2;
        // Centre, poles and equator ends: closed-form values, to 1e-12.
        let (x, y) = hammer_aitoff(0.0, 0.0);
        assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
        let (x, y) = hammer_aitoff(0.0, 90.0);
        assert!(x.abs() < 1e-12 && (y - s2).abs() < 1e-12);
        let (x, y) = hammer_aitoff(180.0, 0.0);
        assert!((x - 2.0 * s2).abs() < 1e-12 && y.abs() < 1e-12);
        // l = 90, b = 0: x = 2 sqrt2 sin45 / sqrt(1 + cos45) = 2 / sqrt(1 + 1/sqrt2).
        let (x, _) = hammer_aitoff(90.0, 0.0);
        assert!((x - 2.0 / (1.0 + 1.0 / s2).sqrt()).abs() < 1e-12);
        // The meridian l = +-180 is the boundary ellipse x^2/8 + y^2/2 = 1.
        for k in -89..=89 {
            let (x, y) = hammer_aitoff(180.0, k as f64);
            assert!((x * x / 8.0 + y * y / 2.0 - 1.0).abs() < 1e-12, "b = {k}");
        }
        // Outside the ellipse the inverse refuses.
        assert!(hammer_aitoff_inverse(2.9, 0.0).is_none());
        assert!(hammer_aitoff_inverse(0.0, 1.5).is_none());
        // Inverse round trip over the sphere (away from the l = 180 seam), to 1e-9 deg.
        for i in 0..100 {
            let l = -179.0 + (i as f64 * 41.3) % 358.0;
            let b = -89.0 + (i as f64 * 17.9) % 178.0;
            let (x, y) = hammer_aitoff(l, b);
            let (l2, b2) = hammer_aitoff_inverse(x, y).unwrap();
            assert!((l - l2).abs() < 1e-9 && (b - b2).abs() < 1e-9, "({l},{b})");
        }
    }

    #[test]
    fn hammer_aitoff_is_equal_area() {
        // Monte-Carlo-free check: the projected area of the band |b| < 10 deg, measured by the
        // fraction of a fine grid inside the ellipse whose inverse has |b| < 10, equals
        // sin(10 deg) of the ellipse area (2 pi sqrt2 sqrt2... = 4 pi) to the grid's 1e-3.
        let n = 1200;
        let (mut inside, mut band) = (0usize, 0usize);
        for i in 0..n {
            for j in 0..n {
                let x = -2.0 * std::f64::consts::SQRT_2 * (1.0 - 2.0 * (i as f64 + 0.5) / n as f64);
                let y = -std::f64::consts::SQRT_2 * (1.0 - 2.0 * (j as f64 + 0.5) / n as f64);
                if let Some((_, b)) = hammer_aitoff_inverse(x, y)
                    && x * x / 8.0 + y * y / 2.0 <= 1.0
                {
                    inside += 1;
                    if b.abs() < 10.0 {
                        band += 1;
                    }
                }
            }
        }
        let frac = band as f64 / inside as f64;
        assert!(
            (frac - 10f64.to_radians().sin()).abs() < 2e-3,
            "frac {frac}"
        );
    }

    #[test]
    fn distance_and_cartesian() {
        let c = Cosmology::default();
        // D = c z / H0 = 299792.458 * 0.1 / 62.3 = 481.2077977528... Mpc.
        assert!((c.distance_mpc(0.1) - 481.207_797_752_809).abs() < 1e-9);
        assert!((c.redshift(c.distance_mpc(0.0421)) - 0.0421).abs() < 1e-15);
        let p = cartesian([10.0, 20.0, 30.0], 90.0, 0.0, 100.0);
        assert!((p[0] - 10.0).abs() < 1e-12 && (p[1] - 120.0).abs() < 1e-12);
        assert!((p[2] - 30.0).abs() < 1e-12);
        assert!(Cosmology::with_h0(-1.0).is_err());
        assert!(Cosmology::with_h0(f64::NAN).is_err());
    }

    #[test]
    fn sexagesimal_parsing() {
        assert!(
            (sexagesimal("00", "42", "44.35").unwrap() - 0.712_319_444_444_444_4).abs() < 1e-12
        );
        // Minus zero degrees keeps its sign.
        assert!((sexagesimal("-00", "30", "00").unwrap() + 0.5).abs() < 1e-12);
        assert!(sexagesimal("12", "61", "0").is_none());
        assert!(sexagesimal("x", "1", "0").is_none());
        assert_eq!(sexagesimal("+10", "", ""), Some(10.0));
    }
}
