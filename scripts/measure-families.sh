#!/usr/bin/env bash
# Measure the fingertip tracker on the scene families (touchless synth --list): each family
# rendered from a few seeds on both sensor models (the Kinect with its measured profile),
# scored per family, then pooled over each group of docs/scene-families.md (the families
# that may be tuned on, and those only ever measured).
# Usage: scripts/measure-families.sh [OUT_DIR]   (builds the release binary first)
# SEEDS="S1 S2 ..." chooses the seeds (default "101 102 103"); CONFIG=FILE scores with that
# engine configuration; a sequence already in OUT_DIR is not rendered again (the same seed
# gives the same frames).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/families}
cargo build --release --quiet
t=target/release/touchless
read -r -a seeds <<< "${SEEDS:-101 102 103}"
families=$("$t" synth --list | grep ' family: ' | awk '{print $1}')
only=$("$t" synth --list | grep ' family: .*(measured only)' | awk '{print $1}')
for f in $families; do
  for s in "${seeds[@]}"; do
    for sensor in tof kinect; do
      d="$out/$f-$s-$sensor"
      [ -f "$d/sequence.json" ] || "$t" synth --family "$f" --seed "$s" --sensor "$sensor" --out "$d" --force > /dev/null &
    done
    wait
  done
done
score() {
  "$t" eval --no-files ${CONFIG:+--config "$CONFIG"} "$@" 2> /dev/null | grep POOLED |
    grep -oE 'recall [0-9.]+% precision [0-9.]+%|error median [0-9.]+ mm'
}
seqs() { for f in $1; do for s in "${seeds[@]}"; do echo "$out/$f-$s-$2"; done; done; }
printf '%-16s %-34s %s\n' family time-of-flight kinect
for f in $families; do
  printf '%-16s %-34s %s\n' "$f" "$(score $(seqs "$f" tof) | head -1)" "$(score $(seqs "$f" kinect) | head -1)"
done
tuned=$(for f in $families; do echo "$only" | grep -qx "$f" || echo "$f"; done)
for sensor in tof kinect; do
  echo "pooled, may be tuned on, $sensor: $(score $(seqs "$tuned" $sensor) | tr '\n' ' ')"
  echo "pooled, measured only, $sensor: $(score $(seqs "$only" $sensor) | tr '\n' ' ')"
done
