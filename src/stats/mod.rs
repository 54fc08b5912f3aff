//! Statistics of normalised cell volumes ("voids", SPEC section 4): the Kiang and Ferenc-Neda
//! PDFs with tail-accurate CDFs and survival functions, histograms, moments, chi^2 and maximum
//! likelihood fits, and the probabilities of large voids. No geometry here: every function takes
//! a plain slice of volumes, so exact cells and lattice counts plug in alike.

pub mod fit;
pub mod laws;
pub mod poisson_voronoi;
pub mod tails;

pub use fit::{ChiSquare, Histogram, KiangFit, Moments, VolumeStatistics, analyse};
pub use laws::VolumeLaw;
