//! A fault injected on purpose, for the tests of the failure agreement (tests/mpi.rs): with
//! `VORONET_FAULT=STEP:RANK` in the environment, the local step `STEP` fails on rank `RANK`
//! (steps: `certify`, a rank's cells of one round; `gather`, rank 0's decoding of the gathered
//! sample). Without the variable nothing changes.

use crate::error::{Error, Result};
use std::sync::OnceLock;

/// The step and rank named by `VORONET_FAULT`, read once.
fn target() -> Option<&'static (String, usize)> {
    static T: OnceLock<Option<(String, usize)>> = OnceLock::new();
    T.get_or_init(|| {
        let v = std::env::var("VORONET_FAULT").ok()?;
        let (step, rank) = v.split_once(':')?;
        Some((step.to_string(), rank.parse().ok()?))
    })
    .as_ref()
}

/// Fails when `VORONET_FAULT` names this step on this rank.
pub(crate) fn inject(step: &str, rank: usize) -> Result<()> {
    match target() {
        Some((s, r)) if s == step && *r == rank => Err(Error::Internal(format!(
            "fault injected at step {step} on rank {rank} (VORONET_FAULT)"
        ))),
        _ => Ok(()),
    }
}
