#!/usr/bin/env bash
# touchless against a contour-and-convexity-defects detector (scripts/contour_baseline.py,
# a few lines of OpenCV) on every scene family, both sensors, scored alike by
# `touchless eval` (the baseline through --tracks).
# Usage: scripts/measure-baseline.sh [OUT_DIR]   (builds the release binary; needs python3
# with numpy and opencv-python-headless). SEEDS="S1 S2 ..." chooses the seeds (default
# "101 102 103") and FAMILIES="A B ..." the families (default all); sequences and baseline
# outputs already in OUT_DIR are not made again (the same seeds give the same frames).
# CONFIG=FILE scores touchless with that engine configuration.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/families}
cargo build --release --quiet
t=target/release/touchless
read -r -a seeds <<< "${SEEDS:-101 102 103}"
families=${FAMILIES:-$("$t" synth --list | grep ' family: ' | awk '{print $1}')}
mkdir -p "$out/baseline"
for f in $families; do
  for s in "${seeds[@]}"; do
    for sensor in tof kinect; do
      d="$out/$f-$s-$sensor"
      [ -f "$d/sequence.json" ] || "$t" synth --family "$f" --seed "$s" --sensor "$sensor" --out "$d" --force > /dev/null
      b="$out/baseline/$f-$s-$sensor.jsonl"
      [ -f "$b" ] || python3 scripts/contour_baseline.py "$d" "$b" &
    done
    wait
  done
done
seqs() { for f in $1; do for s in "${seeds[@]}"; do echo "$out/$f-$s-$2"; done; done; }
score() { "$t" eval --no-files ${CONFIG:+--config "$CONFIG"} "$@" 2> /dev/null | grep POOLED | grep -oE 'recall [0-9.]+% precision [0-9.]+%' | sed 's/recall //; s/ precision / \/ /'; }
printf '%-16s %-17s %-17s %-17s %s\n' family "touchless tof" "contour tof" "touchless kinect" "contour kinect"
for f in $families; do
  printf '%-16s %-17s %-17s %-17s %s\n' "$f" "$(score $(seqs "$f" tof))" "$(score --tracks "$out/baseline" $(seqs "$f" tof))" \
    "$(score $(seqs "$f" kinect))" "$(score --tracks "$out/baseline" $(seqs "$f" kinect))"
done
printf '%-16s %-17s %-17s %-17s %s\n' pooled "$(score $(seqs "$families" tof))" "$(score --tracks "$out/baseline" $(seqs "$families" tof))" \
  "$(score $(seqs "$families" kinect))" "$(score --tracks "$out/baseline" $(seqs "$families" kinect))"
