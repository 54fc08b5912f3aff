//! Photometry: luminosity functions, magnitudes and fluxes, the joint distribution of galaxies
//! in redshift and flux, N(z) in flux bands (closed form and quadrature), the photometric
//! maximum z_pos-max, its maximum-likelihood estimates, the Malmquist bias, a synthetic
//! flux-limited catalog and the photometric test on a catalog (SPEC section 5; the paper's
//! "Useful formulas", "Photometric test on the catalog" and appendix A).
//!
//! Units: D = c z / H0 [Mpc], flux [L_sun/Mpc^2], luminosity [L_sun], densities [Mpc^-3].
//! Theory and choices: `docs/photometry.md`.

// `!(a < b)` is used on purpose throughout: it also rejects NaN parameters.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod flux;
pub mod lf;
pub mod malmquist;
pub mod mle;
pub mod nz;
pub mod nztest;
pub mod synthetic;
pub mod zmax;

pub use flux::{C_KMS, FluxBand, PhotometricSetup};
pub use lf::{Lf, MassLuminosity, Schechter};
pub use malmquist::Completeness;
