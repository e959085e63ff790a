#!/usr/bin/env bash
# Rebuild the hand-part forest that ships in src/forest/shipped.tlf: three trees of depth 20
# trained on 2000 rendered scenes of every family but the four held out (arm-top,
# second-person, clutter, children), seed 1. Training renders its own frames, so the same
# build and seed give the same file. About 15 minutes on two cores.
# Usage: scripts/train-shipped-forest.sh [OUT]   (default src/forest/shipped.tlf)
set -euo pipefail
out=${1:-$(dirname "$0")/../src/forest/shipped.tlf}
cargo run --release --quiet -- train forest --frames 2000 --pixels 500 --candidates 400 --depth 20 --seed 1 --out "$out"
