//! FITS binary tables, read and written by hand (no C library): [`header`] cards,
//! [`bintable`] decoding, [`catalog`] mapping of columns to catalog rows and point sets,
//! [`writer`] the catalog writer.

pub mod bintable;
pub mod catalog;
pub mod header;
pub mod writer;

pub use bintable::{Column, HduSelect, Kind, Table, is_fits_path, split_spec};
pub use catalog::{Points, read_catalog, read_points};
pub use header::{Header, Keywords, Value};
pub use writer::write_fits;
