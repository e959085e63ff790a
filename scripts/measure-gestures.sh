#!/usr/bin/env bash
# Measure the gesture layer on sequences its thresholds were not tuned on: the gesture
# scripts with seeds 500-528 (tuning used other seeds), both sensor models, hand scales
# 0.8-1.2, plus the idle-motion scripts for false events per minute.
# Usage: scripts/measure-gestures.sh [OUT_DIR]   (builds the release binary first)
# SEEDS="B1 B2 ..." renders one set per base seed B (time-of-flight seeds B..B+8, Kinect
# B+20..B+28) and pools them all: more events per kind than one set's three to eight.
# The default is the single set with base 500.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/heldout-gestures}
cargo build --release --quiet
t=target/release/touchless
scales=(0.8 0.9 1.0 1.1 1.2 0.85 0.95 1.05 1.15)
read -r -a bases <<< "${SEEDS:-500}"
for base in "${bases[@]}"; do
  # One set keeps the historical layout; several are told apart by their base.
  prefix=""
  if [ "${#bases[@]}" -gt 1 ]; then prefix="$base-"; fi
  i=0
  for sc in swipe swipe-two-hands zoom push select grasp window rotate idle; do
    "$t" synth --script "$sc" --out "$out/$prefix$sc-tof" --seed $((base + i)) --hand-scale "${scales[$i]}" --no-labels --force > /dev/null &
    "$t" synth --script "$sc" --sensor kinect --out "$out/$prefix$sc-kinect" --seed $((base + 20 + i)) --hand-scale "${scales[$(((i + 4) % 9))]}" --no-labels --force > /dev/null
    wait
    i=$((i + 1))
  done
done
echo "== time-of-flight"
"$t" eval "$out"/*-tof | sed -n '/POOLED gestures/,$p'
echo "== kinect"
"$t" eval "$out"/*-kinect | sed -n '/POOLED gestures/,$p'
echo "== idle only"
"$t" eval "$out"/*idle-tof "$out"/*idle-kinect | sed -n '/POOLED gestures/,$p'
