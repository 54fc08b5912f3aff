//! voronet: the catalogs of galaxies modelled as the faces of an exact 3D Poissonian Voronoi
//! network (Zaninetti, "A geometrical model for the catalogs of galaxies").
//!
//! The cells are built exactly by clipping half-spaces (every decision certified by exact
//! predicates, `docs/exactness.md`), the faces are shared between neighbours, and everything an
//! astronomer measures is built on them: analytic sections by planes, survey slices and spheres,
//! galaxies sampled on the faces under the paper's photometric laws, void-volume statistics,
//! pair counts and correlation functions, real catalogs in and out.
//!
//! # Quick start
//!
//! Tessellate Poisson seeds in a periodic box and check the classical Poisson-Voronoi numbers:
//!
//! ```
//! use voronet::{Domain, Options, Tessellation};
//!
//! let domain = Domain::cube(1.0, true)?; // periodic unit cube
//! let seeds = voronet::seeds::try_poisson(2000, &domain, 7)?;
//! let t = Tessellation::new(&domain, &seeds, &Options::default())?;
//! let s = t.summary();
//! // The cells tile the box: their volumes sum to its volume (to rounding).
//! assert!((s.total_volume - 1.0).abs() < 1e-12);
//! // Mean number of faces of a Poisson-Voronoi cell: 48 pi^2 / 35 + 2 = 15.535 (sd of the
//! // mean over 2000 cells ~0.075; 5 sd allowed).
//! let theory = voronet::stats::poisson_voronoi::mean_faces();
//! assert!((s.mean_faces - theory).abs() < 0.4, "{} vs {theory}", s.mean_faces);
//! # Ok::<(), voronet::Error>(())
//! ```
//!
//! Cut it with a plane (the paper's `V_p(2,3)`): the total length of the face segments per unit
//! area is L_A = (pi / 4) S_V, with the face area per volume S_V = 2.9105 n^(1/3):
//!
//! ```
//! # use voronet::{Domain, Options, Tessellation};
//! # let domain = Domain::cube(1.0, true)?;
//! # let seeds = voronet::seeds::try_poisson(2000, &domain, 7)?;
//! # let t = Tessellation::new(&domain, &seeds, &Options::default())?;
//! let cut = voronet::sections::plane::plane_section(&t, 0.5)?;
//! let la = cut.total_length() / 1.0; // the plane's area in the unit cube is 1
//! let sv = voronet::stats::poisson_voronoi::face_area_per_volume(2000.0);
//! let expected = std::f64::consts::FRAC_PI_4 * sv;
//! assert!((la / expected - 1.0).abs() < 0.1, "{la} vs {expected}"); // one plane: ~3% scatter
//! # Ok::<(), voronet::Error>(())
//! ```
//!
//! Fit the paper's volume laws to the normalised cell volumes (Table 3):
//!
//! ```
//! # use voronet::{Domain, Options, Tessellation};
//! # let domain = Domain::cube(1.0, true)?;
//! # let seeds = voronet::seeds::try_poisson(2000, &domain, 7)?;
//! # let t = Tessellation::new(&domain, &seeds, &Options::default())?;
//! let volumes: Vec<f64> = t.cells.iter().map(|c| c.volume).collect();
//! let v = voronet::stats::analyse(&volumes, 20)?;
//! // Normalised volumes have mean 1 exactly; the Kiang shape fitted by maximum likelihood is
//! // near 5.6 (the variance of the normalised volume, 0.1790, gives 1 / 0.179 = 5.59).
//! assert!((v.moments.mean - 1.0).abs() < 1e-12);
//! assert!((v.kiang_mle.shape / 5.59 - 1.0).abs() < 0.1, "{}", v.kiang_mle.shape);
//! # Ok::<(), voronet::Error>(())
//! ```
//!
//! The photometric side needs no network: the maximum of N(z) in a flux band (the paper's
//! z_pos-max, `docs/photometry.md`):
//!
//! ```
//! use voronet::photometry::{PhotometricSetup, Lf, zmax::zpos_max_band};
//!
//! let c = PhotometricSetup::default(); // the paper's H0 = 62.3, h = 0.623, M_sun(bJ) = 5.33
//! let (schechter, _ml) = Lf::paper_presets(&c)?;
//! let z = zpos_max_band(&schechter, &c, &c.band(15.27, 15.65)?)?;
//! assert!((z - 0.0338).abs() < 5e-5, "{z}"); // docs/photometry.md, Table 1 row 15.27-15.65
//! # Ok::<(), voronet::Error>(())
//! ```
//!
//! # Layers
//!
//! Each module imports only from the layers before it (`docs/architecture.md`):
//!
//! 1. **Geometry core**: [`geometry`] (exact predicates), [`cell`] (the convex cell clipped by
//!    half-spaces), [`tessellate`] (neighbour search; the tessellation with shared faces),
//!    [`seeds`] (point sets), [`numeric`] (small solvers and special functions).
//! 2. **On the network**: [`sections`] (planes, slices, spheres), [`lattice`] (the paper's
//!    pixel method, a cross-check), [`sampling`] (points on the faces), [`volumes`] (which
//!    cells enter the void statistics).
//! 3. **Measurements and laws**: [`stats`] (volume laws, fits, tails), [`photometry`]
//!    (luminosity functions, N(z), z_pos-max), [`correlation`] (pair counts, estimators),
//!    [`catalog`] (real catalogs, coordinates, CSV and FITS), [`surveys`] (the simulated
//!    surveys: the sampler under the photometric laws).
//! 4. **Edges**: [`plots`] (figures, feature `plots`), [`paper`] (the reproduction, features
//!    `plots` + `fits`), [`output`] and [`input`] (files), [`limits`] (size limits).
//!
//! # Features
//!
//! `cli` (default: the `voronet` binary; implies `plots` and `fits`), `plots` (PNG/SVG through
//! plotters), `fits` (FITS reader and writer). `cargo build --no-default-features --lib` builds
//! the core with none of clap, indicatif, anyhow, plotters, image or flate2.

pub mod catalog;
pub mod cell;
pub mod correlation;
pub mod cosmology;
pub(crate) mod delaunay;
#[cfg(feature = "mpi")]
pub mod distributed;
pub mod error;
pub mod geometry;
pub mod input;
pub mod lattice;
pub mod limits;
pub mod numeric;
pub mod output;
#[cfg(all(feature = "plots", feature = "fits"))]
pub mod paper;
pub mod photometry;
#[cfg(feature = "plots")]
pub mod plots;
pub mod presets;
pub mod rng;
pub mod sampling;
pub mod sections;
pub mod seeds;
pub mod stats;
pub mod surveys;
pub mod tessellate;
pub mod vec3;
pub mod volumes;

pub use error::{Error, Result};

// The curated entry points (each documented where it is defined).
pub use catalog::{Catalog, Format, Galaxy, ReadOptions};
pub use sampling::{AreaTable, FacePoint, Region, Shell, SkyMask, Thickness};
pub use sections::plane::{PlaneSection, plane_section};
pub use sections::slice::{FaceInSlice, Slice, slice_section};
pub use sections::sphere::{Arc, sphere_section};
pub use stats::{VolumeLaw, VolumeStatistics, analyse};
pub use tessellate::{
    CellId, CellView, Domain, Face, FaceId, FaceView, Neighbor, Options, Polygon, PolygonIter,
    Summary, Tessellation,
};
