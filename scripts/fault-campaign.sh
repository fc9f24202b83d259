#!/usr/bin/env bash
# The fault campaign: the paper's law and the baselines through the emulated UART,
# (1) frame drop rate × corruption rate, (2) one-way latency; 20 s runs of Section 4.
# The no-adaptation baseline runs with the switching gain `compare` chose for it
# (rho = 10). Writes out/campaign/{drop-corrupt,latency}/sweep_<law>.{csv,png}.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p tsmc-hil
bin=target/release/tsmc-hil
for grid in "drop-corrupt --vary link.drop=0:0.4:5 --vary link.corrupt=0:0.4:5" \
            "latency --vary link.latency=0:0.0004:9"; do
  set -- $grid
  name=$1; shift
  "$bin" sweep --quiet --duration 20 --laws paper,linear,tracking-only --out "out/campaign/$name" "$@"
  "$bin" sweep --quiet --duration 20 --laws no-adaptation --rho 10 --out "out/campaign/$name" "$@"
done
