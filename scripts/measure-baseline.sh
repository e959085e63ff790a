#!/usr/bin/env bash
# touchless against a contour-and-convexity-defects detector (scripts/contour_baseline.py,
# a few lines of OpenCV) on every scene family, both sensors, scored alike by
# `touchless eval` (the baseline through --tracks).
# Usage: scripts/measure-baseline.sh [OUT_DIR]   (builds the release binary; needs python3
# with numpy and opencv-python-headless). SEEDS="S1 S2 ..." chooses the seeds (default
# "101 102 103"); sequences already rendered in OUT_DIR by scripts/measure-families.sh are
# rendered again (the same seeds give the same frames).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/families}
cargo build --release --quiet
t=target/release/touchless
read -r -a seeds <<< "${SEEDS:-101 102 103}"
families=$("$t" synth --list | grep ' family: ' | awk '{print $1}')
mkdir -p "$out/baseline"
for f in $families; do
  for s in "${seeds[@]}"; do
    for sensor in tof kinect; do
      d="$out/$f-$s-$sensor"
      [ -f "$d/sequence.json" ] || "$t" synth --family "$f" --seed "$s" --sensor "$sensor" --out "$d" --force > /dev/null
      python3 scripts/contour_baseline.py "$d" "$out/baseline/$f-$s-$sensor.jsonl" &
    done
    wait
  done
done
score() { "$t" eval --no-files "$@" 2> /dev/null | grep POOLED | grep -oE 'recall [0-9.]+% precision [0-9.]+%' | sed 's/recall //; s/ precision / \/ /'; }
printf '%-16s %-17s %-17s %-17s %s\n' family "touchless tof" "contour tof" "touchless kinect" "contour kinect"
for f in $families; do
  printf '%-16s %-17s %-17s %-17s %s\n' "$f" "$(score "$out/$f"-*-tof)" "$(score --tracks "$out/baseline" "$out/$f"-*-tof)" \
    "$(score "$out/$f"-*-kinect)" "$(score --tracks "$out/baseline" "$out/$f"-*-kinect)"
done
printf '%-16s %-17s %-17s %-17s %s\n' pooled "$(score "$out"/*-tof)" "$(score --tracks "$out/baseline" "$out"/*-tof)" \
  "$(score "$out"/*-kinect)" "$(score --tracks "$out/baseline" "$out"/*-kinect)"
