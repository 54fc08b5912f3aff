//! Two-point correlation functions (SPEC section 7): an exact linked-cell pair counter
//! ([`pairs`]), the natural and Landy-Szalay estimators with Poisson and jackknife errors
//! ([`estimators`]), random catalogs ([`randoms`]), power-law fits ([`fit`]) and the paper's
//! local analysis on thick Voronoi faces ([`thick`]), and the inputs of a measurement read
//! and assembled from files and options ([`input`]).

mod bins;
pub mod estimators;
pub mod fit;
mod grid;
pub mod input;
mod kernel;
pub mod modes;
pub mod pairs;
pub mod randoms;
pub mod survey;
pub mod thick;

pub use estimators::{Estimator, Normalised, XiBin, xi};
pub use fit::{PowerLaw, fit_power_law};
pub use modes::{
    Bins2, Kind, Los, count_auto2, count_auto2_with, count_cross2, count_cross2_with,
    count_theta_auto, count_theta_cross,
};
pub use pairs::{
    Bins, Boundary, Config, Kernel, PairCounts, Sample, Workspace, count_auto, count_auto_with,
    count_cross, count_cross_with,
};
