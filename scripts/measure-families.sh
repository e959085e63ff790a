#!/usr/bin/env bash
# Measure the fingertip tracker on the scene families (touchless synth --list), which no
# rule or key of the tracker was made on: each family rendered from a few seeds on both
# sensor models (the Kinect with its measured profile), scored per family and pooled.
# Usage: scripts/measure-families.sh [OUT_DIR]   (builds the release binary first)
# SEEDS="S1 S2 ..." chooses the seeds (default "101 102 103").
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/families}
cargo build --release --quiet
t=target/release/touchless
read -r -a seeds <<< "${SEEDS:-101 102 103}"
families=$("$t" synth --list | grep ' family: ' | awk '{print $1}')
for f in $families; do
  for s in "${seeds[@]}"; do
    "$t" synth --family "$f" --seed "$s" --sensor tof --out "$out/$f-$s-tof" --force > /dev/null &
    "$t" synth --family "$f" --seed "$s" --sensor kinect --out "$out/$f-$s-kinect" --force > /dev/null
    wait
  done
done
score() { "$t" eval "$@" 2> /dev/null | grep POOLED | grep -oE 'recall [0-9.]+% precision [0-9.]+%|error median [0-9.]+ mm'; }
printf '%-16s %-34s %s\n' family time-of-flight kinect
for f in $families; do
  printf '%-16s %-34s %s\n' "$f" "$(score "$out/$f"-*-tof | head -1)" "$(score "$out/$f"-*-kinect | head -1)"
done
echo "pooled: time-of-flight $(score "$out"/*-tof | tr '\n' ' ')"
echo "pooled: kinect $(score "$out"/*-kinect | tr '\n' ' ')"
