//! Distributed runs over MPI (feature `mpi`; docs/distributed.md): the tessellation with
//! halos of whole grid blocks and certified cells, and pair counts with halos within the
//! counting reach. Layer: above `tessellate` and `correlation`, below the CLI.

pub mod codec;
pub mod comm;
pub mod decompose;
mod fault;
pub mod input;
pub mod paircount;
pub mod simulate;
pub mod tessellate;

pub use comm::{Comm, launched_by_mpi};
