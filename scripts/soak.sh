#!/usr/bin/env bash
# The soak run (scenarios/soak.toml): one simulated hour with projection, and the same
# hour with a box that never binds. Writes out/soak/{projected,free}/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p tsmc-hil
bin=target/release/tsmc-hil
"$bin" --scenario scenarios/soak.toml --quiet --out out/soak/projected "$@"
"$bin" --scenario scenarios/soak.toml --quiet --out out/soak/free "$@" \
  --set 'controller.projection_lower=[-1e30,-1e30,-1e30,-1e30,-1e30,-1e30,-1e30]' \
  --set 'controller.projection_upper=[1e30,1e30,1e30,1e30,1e30,1e30,1e30]'
