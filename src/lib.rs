//! voronet: the catalogs of galaxies modelled as the faces of an exact 3D Poissonian Voronoi
//! network (Zaninetti, "A geometrical model for the catalogs of galaxies").
//!
//! Layers (each depends only on those above it): `geometry` (exact predicates), `cell` (the
//! convex cell clipped by half-spaces), `tessellate` (neighbour search and the tessellation with
//! shared faces), then the `sections`, `lattice`, `sampling` (points on the faces), `photometry`,
//! `stats`, `correlation`, `catalog`, `surveys` (the paper's simulated catalogs: sampling under
//! the photometric laws, as catalogs), `plots`, `paper`. Only `output`, `paper`, catalogs and
//! plots touch files.

pub mod catalog;
pub mod cell;
pub mod correlation;
pub mod cosmology;
pub mod error;
pub mod geometry;
pub mod input;
pub mod lattice;
pub mod limits;
pub mod output;
pub mod paper;
pub mod photometry;
pub mod plots;
pub mod presets;
pub mod rng;
pub mod sampling;
pub mod sections;
pub mod seeds;
pub mod stats;
pub mod surveys;
pub mod tessellate;
pub mod voids;

pub use error::{Error, Result};
