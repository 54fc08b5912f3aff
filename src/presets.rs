//! The paper's parameter presets, in one place (SPEC sections 1, 6 and 7).

use crate::error::{Error, Result};
use crate::tessellate::Domain;

/// Pixels per side of the paper's grid P(i,j,k) in the local thick-face analysis (its 60^3
/// lattice over the local correlation box).
pub const THICK_FACE_PIXELS: usize = 60;

/// The network of the paper's 2dFGRS/RC3 simulations: N_s seeds in a cube `amplify` times the
/// analysis cube, centred on the observer at the origin. Distances in km/s (r = c z).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NetworkPreset {
    /// Number of Poisson seeds N_s.
    pub seeds: usize,
    /// Side of the analysis cube (km/s, or Mpc when H0 is applied).
    pub side: f64,
    /// Ratio of the seeded cube's side to the analysis cube's side (>= 1).
    pub amplify: f64,
}

impl NetworkPreset {
    /// The paper's run: N_s = 137,998, side = 131,908 km/s, amplify = 1.2.
    pub const PAPER: NetworkPreset = NetworkPreset {
        seeds: 137_998,
        side: 131_908.0,
        amplify: 1.2,
    };

    /// The paper's local correlation box: N_s = 12, side = 96.24 Mpc, amplify = 1.2.
    pub const LOCAL_CORRELATION: NetworkPreset = NetworkPreset {
        seeds: 12,
        side: 96.24,
        amplify: 1.2,
    };

    /// Checks the parameters.
    pub fn validate(&self) -> Result<()> {
        if self.seeds == 0 {
            return Err(Error::param(
                "seeds",
                self.seeds,
                "at least one seed is needed",
            ));
        }
        if !(self.side.is_finite() && self.side > 0.0) {
            return Err(Error::param(
                "side",
                self.side,
                "must be a positive finite length",
            ));
        }
        if !(self.amplify.is_finite() && self.amplify >= 1.0) {
            return Err(Error::param("amplify", self.amplify, "must be >= 1"));
        }
        Ok(())
    }

    /// The seeded (walled) box, centred on the origin: side * amplify.
    pub fn seeded_box(&self) -> Result<Domain> {
        self.validate()?;
        let a = 0.5 * self.side * self.amplify;
        Domain::new([-a; 3], [a; 3], false)
    }

    /// The analysis cube, centred on the origin.
    pub fn analysis_box(&self) -> Result<Domain> {
        self.validate()?;
        let a = 0.5 * self.side;
        Domain::new([-a; 3], [a; 3], false)
    }

    /// Mean cell volume in the seeded box.
    pub fn mean_cell_volume(&self) -> f64 {
        (self.side * self.amplify).powi(3) / self.seeds as f64
    }

    /// N_s that gives a mean cell volume equal to that of a sphere of diameter `d` (the mean
    /// void diameter), for the seeded box: N_s = V_box / (pi d^3 / 6).
    pub fn seeds_for_mean_diameter(side: f64, amplify: f64, d: f64) -> Result<usize> {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::param("diameter", d, "must be positive"));
        }
        let v = (side * amplify).powi(3);
        Ok((v / (std::f64::consts::PI * d.powi(3) / 6.0))
            .round()
            .max(1.0) as usize)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_preset_boxes() {
        let p = NetworkPreset::PAPER;
        let b = p.seeded_box().unwrap();
        // 131,908 * 1.2 = 158,289.6 km/s
        assert!((b.side()[0] - 158_289.6).abs() < 1e-9);
        assert_eq!(b.lo[0], -b.hi[0]);
        assert!(NetworkPreset { amplify: 0.9, ..p }.seeded_box().is_err());
        // Equivalent-sphere diameter of the paper's mean cell: (6 V / pi)^(1/3) = 3,800.4 km/s.
        let d = (6.0 * p.mean_cell_volume() / std::f64::consts::PI).cbrt();
        assert!((d - 3800.39).abs() < 0.01, "{d}");
        assert_eq!(
            NetworkPreset::seeds_for_mean_diameter(p.side, p.amplify, d).unwrap(),
            p.seeds
        );
    }
}
