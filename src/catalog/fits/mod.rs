//! FITS binary tables, read and written by hand (no C library): [`header`] cards,
//! [`bintable`] decoding, [`catalog`] mapping of columns to catalog rows and point sets,
//! [`writer`] the catalog writer. File names ([`is_fits_path`], [`split_spec`]) are understood
//! in every build; reading and writing need the `fits` feature (on by default) and return an
//! error naming it otherwise.

mod path;
pub use path::{HduSelect, is_fits_path, split_spec};

#[cfg(feature = "fits")]
pub mod bintable;
#[cfg(feature = "fits")]
pub mod catalog;
#[cfg(feature = "fits")]
pub mod header;
#[cfg(feature = "fits")]
pub mod writer;

#[cfg(feature = "fits")]
pub use bintable::{Column, Kind, Table};
#[cfg(feature = "fits")]
pub use catalog::{Points, read_catalog, read_points};
#[cfg(feature = "fits")]
pub use header::{Header, Keywords, Value};
#[cfg(feature = "fits")]
pub use writer::write_fits;

#[cfg(not(feature = "fits"))]
mod disabled {
    use crate::catalog::{Catalog, ReadOptions};
    use crate::error::{Error, Result};
    use std::path::Path;

    /// Points and optional weights, as with the `fits` feature.
    pub type Points = (Vec<[f64; 3]>, Option<Vec<f64>>);

    fn off(path: &Path) -> Error {
        Error::Input(format!(
            "{}: FITS needs voronet built with the `fits` feature",
            path.display()
        ))
    }

    /// Without the `fits` feature: an error naming the feature.
    pub fn read_catalog(path: &Path, _opts: &ReadOptions) -> Result<Catalog> {
        Err(off(path))
    }

    /// Without the `fits` feature: an error naming the feature.
    pub fn read_points(path: &Path) -> Result<Points> {
        Err(off(path))
    }

    /// Without the `fits` feature: an error naming the feature.
    pub fn write_fits(_cat: &Catalog, path: &Path, _extra: &[(String, String)]) -> Result<()> {
        Err(off(path))
    }
}
#[cfg(not(feature = "fits"))]
pub use disabled::{Points, read_catalog, read_points, write_fits};
