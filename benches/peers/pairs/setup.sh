#!/usr/bin/env bash
# Builds the Corrfunc peer in a venv under target/peers/ (idempotent). Needs Debian libgsl-dev.
set -euo pipefail
root="$(cd "$(dirname "$0")/../../.." && pwd)"
venv="$root/target/peers/venv"
if ! dpkg -s libgsl-dev >/dev/null 2>&1; then
  echo "installing libgsl-dev (Corrfunc needs GSL)" >&2
  apt-get install -y libgsl-dev >&2
fi
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c 'import Corrfunc' 2>/dev/null; then
  mkdir -p "$root/target/peers"
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet numpy 'Corrfunc==2.5.3' >&2
fi
echo "$venv/bin/python"
