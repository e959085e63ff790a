#!/usr/bin/env bash
# Measure the gesture layer on sequences its thresholds were not tuned on: the gesture
# scripts with seeds 500-511 (tuning used seeds 1 and 2), both sensor models, hand scales
# 0.8-1.2, plus the idle-motion scripts for false events per minute.
# Usage: scripts/measure-gestures.sh [OUT_DIR]   (builds the release binary first)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/heldout-gestures}
cargo build --release --quiet
t=target/release/touchless
scales=(0.8 0.9 1.0 1.1 1.2 0.85 0.95 1.05 1.15)
i=0
for sc in swipe swipe-two-hands zoom push select grasp window rotate idle; do
  "$t" synth --script "$sc" --out "$out/$sc-tof" --seed $((500 + i)) --hand-scale "${scales[$i]}" --no-labels --force > /dev/null &
  "$t" synth --script "$sc" --sensor kinect --out "$out/$sc-kinect" --seed $((520 + i)) --hand-scale "${scales[$(((i + 4) % 9))]}" --no-labels --force > /dev/null
  wait
  i=$((i + 1))
done
echo "== time-of-flight"
"$t" eval "$out"/*-tof | sed -n '/POOLED gestures/,$p'
echo "== kinect"
"$t" eval "$out"/*-kinect | sed -n '/POOLED gestures/,$p'
echo "== idle only"
"$t" eval "$out"/idle-tof "$out"/idle-kinect | sed -n '/POOLED gestures/,$p'
