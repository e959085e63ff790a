#!/usr/bin/env bash
# Compare two builds of touchless on a fixed list of sequences: every built-in script on both
# sensor models (the script as written and a randomised variant), and the real captures in
# ../shared/data/real/ when they are there. The sequences are rendered once, by OLD; both
# builds then track each one, and the outputs must be byte-identical. Renders are compared
# too: NEW renders each script again and the frames must match OLD's bit for bit.
# OLD's renders are kept in OUT_DIR/seq and reused by later runs: use a fresh OUT_DIR for
# another OLD.
# Usage: scripts/compare-outputs.sh OLD_BIN NEW_BIN [OUT_DIR]
#   (FRAMES=N renders only the first N frames of each script; default 150)
set -euo pipefail
old=${1:?usage: compare-outputs.sh OLD_BIN NEW_BIN [OUT_DIR]}
new=${2:?usage: compare-outputs.sh OLD_BIN NEW_BIN [OUT_DIR]}
out=${3:-target/compare}
frames=${FRAMES:-150}
real=$(dirname "$0")/../../shared/data/real
mkdir -p "$out"
seqs=()
for sc in $("$old" synth --list | grep -v ' family: ' | awk '{print $1}'); do
  for sensor in tof kinect; do
    for seed in none 7; do
      d="$out/seq/$sc-$sensor-$seed"
      extra=()
      [ "$seed" != none ] && extra=(--seed "$seed")
      [ -f "$d/sequence.json" ] || "$old" synth --script "$sc" --sensor "$sensor" --frames "$frames" --out "$d" --force "${extra[@]}" > /dev/null 2>&1
      "$new" synth --script "$sc" --sensor "$sensor" --frames "$frames" --out "$d.new" --force "${extra[@]}" > /dev/null 2>&1
      seqs+=("seq:$d")
    done
  done
done
if [ -d "$real" ]; then
  for d in "$real"/*/; do
    [ -f "$d/sequence.json" ] && seqs+=("seq:${d%/}")
  done
fi
same=0 differ=0 render_differ=0
for s in "${seqs[@]}"; do
  name=$(basename "${s#seq:}")
  "$old" track "$s" --out "$out/$name.old.jsonl" 2> /dev/null || echo "old failed on $s"
  "$new" track "$s" --out "$out/$name.new.jsonl" 2> /dev/null || echo "new failed on $s"
  if cmp -s "$out/$name.old.jsonl" "$out/$name.new.jsonl"; then
    same=$((same + 1))
  else
    differ=$((differ + 1))
    echo "tracking differs: $s"
  fi
  d=${s#seq:}
  if [ -d "$d.new" ] && ! diff -rq "$d" "$d.new" > /dev/null; then
    render_differ=$((render_differ + 1))
    echo "render differs: $d"
  fi
done
echo "tracking: $same identical, $differ different; renders: $render_differ different"
[ "$differ" -eq 0 ] && [ "$render_differ" -eq 0 ]
