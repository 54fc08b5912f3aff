//! Reproducible random streams: one PCG64 stream per (seed, purpose), so that independent
//! parts of a computation (randoms, samplers, jackknife draws) never share a stream and the
//! results depend only on the seed.

use rand::SeedableRng;
use rand_pcg::Pcg64;

/// The per-purpose RNG stream of (seed, purpose).
pub fn stream(seed: u64, purpose: u64) -> Pcg64 {
    Pcg64::seed_from_u64(seed ^ purpose.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}
