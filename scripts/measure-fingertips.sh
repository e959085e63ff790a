#!/usr/bin/env bash
# Re-measure fingertip tracking on the held-out set of issue 3's closing note: scripts never
# used in tuning, seeds 300-305 (tof) and 400-405 (kinect), hand scales 0.8-1.2.
# Usage: scripts/measure-fingertips.sh [OUT_DIR]   (builds the release binary first)
# BASE=B renders a fresh set instead: time-of-flight seeds B..B+5, Kinect B+100..B+105.
# SCRIPTS=other renders the other nine built-in scripts instead (the ones tuning looked at:
# counting, swipe, zoom, select, window, letters, two users, the vocabulary, fast; seeds
# B..B+8 and B+100..B+108, scales 0.8-1.2).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/heldout}
cargo build --release --quiet
t=target/release/touchless
base=${BASE:-300}
if [ "${SCRIPTS:-heldout}" = other ]; then
  scripts=(swipe zoom select window counting two-users fast letters vocabulary)
  scales=(0.8 0.9 1.0 1.1 1.2 0.85 0.95 1.05 1.15)
  shift_k=4
else
  scripts=(two-hands push grasp rotate edge swipe-two-hands)
  scales=(0.8 0.9 1.0 1.1 1.2 0.85)
  shift_k=3
fi
n=${#scripts[@]}
i=0
for sc in "${scripts[@]}"; do
  "$t" synth --script "$sc" --out "$out/$sc-tof" --seed $((base + i)) --hand-scale "${scales[$i]}" --force > /dev/null
  "$t" synth --script "$sc" --sensor kinect --out "$out/$sc-kinect" --seed $((base + 100 + i)) --hand-scale "${scales[$(((i + shift_k) % n))]}" --force > /dev/null
  i=$((i + 1))
done
echo "== time-of-flight"
"$t" eval "$out"/*-tof
echo "== kinect"
"$t" eval "$out"/*-kinect
