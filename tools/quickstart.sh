#!/usr/bin/env bash
# Build wavetank, run the quickstart case (about a minute on 2 cores) and print its comparison
# with linear wave theory and wavemaker theory (Eq. 15).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --workspace --bins
mkdir -p runs
./target/release/wavetank run cases/quickstart.json --out runs/quickstart.mcap --force
./target/release/wavetank-analyze report runs/quickstart.mcap --plots runs/quickstart-plots
echo "figures: runs/quickstart-plots/"
