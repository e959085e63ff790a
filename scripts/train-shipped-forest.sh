#!/usr/bin/env bash
# Rebuild the hand-part forest that ships in src/forest/shipped.tlf: three trees of depth 20
# trained on 5000 rendered scenes of every family but the five that are only measured
# (arm-top, forearm-in-view, second-person, clutter, children; docs/scene-families.md), seed 1. The letters family is named seven times, so
# half the scenes show a letter: the letter votes need many frames of each letter. Training
# renders its own frames, so the same build and seed give the same file. Then the letter
# confidence is calibrated through the engine (`touchless train calibrate`, its default
# scenes, seeds from 1000). About 15 minutes on two cores.
# Usage: scripts/train-shipped-forest.sh [OUT]   (default src/forest/shipped.tlf)
set -euo pipefail
out=${1:-$(dirname "$0")/../src/forest/shipped.tlf}
families=arm-bottom,arm-side,seated,torso-near,torso-far,no-torso
families=$families,letters,letters,letters,letters,letters,letters,letters
cargo run --release --quiet -- train forest --families "$families" --frames 5000 --pixels 250 \
  --candidates 250 --depth 20 --seed 1 --out "$out"
cargo run --release --quiet -- train calibrate --forest "$out" --out "$out"
