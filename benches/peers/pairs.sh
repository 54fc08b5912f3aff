#!/usr/bin/env bash
# Pair counts: voronet against Corrfunc (PyPI 2.5.3) on the same points, same bins, same
# thread count, interleaved, median of 3 (--quick: 1 run on fewer points). Prints one markdown
# table for every binning and mode Corrfunc also has (DD r, DDrppi, DDsmu, DDtheta), walled and
# periodic, with a column saying whether the counts are identical bin by bin.
# Usage: benches/peers/pairs.sh [--quick]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
cd "$root"
py="$(benches/peers/pairs/setup.sh)"
cargo build --release --quiet --bin voronet
exec "$py" benches/peers/pairs/run.py --voronet "$root/target/release/voronet" \
  --work "$root/target/peers/pairs" "$@"
