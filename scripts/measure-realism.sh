#!/usr/bin/env bash
# Compare renders with real depth: the 24 letters rendered as one signer would make them
# (Kinect model, mirrored as OpenNI delivers it) against real Kinect crops of the same
# letters, by a nearest-neighbour letter matcher trained on the renders only, and by the
# sensor's statistics (plane residual, holes, shadow band and side, outline complexity).
# Usage: scripts/measure-realism.sh [REAL_SEQ] [OUT_DIR]
#   REAL_SEQ defaults to ../shared/data/real/surrey-asl-letters.
# BASIC=1 renders as the built-in scripts do (capsules, the basic Kinect), for comparison.
# The look of the measured renders:
#   --blend 8      smooth union of each hand's capsules (mm);
#   --measured     the Kinect profile measured against real frames;
#   --breadth 1.2  the real signer's hand breadth against the default;
#   --radius 100   the crop keeps what lies within 100 mm of the palm's middle.
# (--scale, --roll, --pitch, --yaw and --forearm set the signer's size and mean posture;
# none of them moved the matcher beyond its noise, so the look leaves them at their
# defaults.)
# CALIBRATE=1 also fits a turn per letter to the geometry of half the real crops (the first
# three of each letter) and reports the matcher on the other half too.
set -euo pipefail
cd "$(dirname "$0")/.."
real=${1:-../shared/data/real/surrey-asl-letters}
out=${2:-target/realism}
mkdir -p "$out"
cargo build --release --quiet --example realism
look=(--blend 8 --measured --breadth 1.2 --radius 100)
if [ "${BASIC:-0}" = 1 ]; then look=(); fi
if [ "${CALIBRATE:-0}" = 1 ]; then look+=(--calibrate); fi
target/release/examples/realism "$real" "${look[@]}" --variants "${VARIANTS:-20}" --seed "${SEED:-1}" \
  --montage "$out/montage.png" --sheet "$out/sheet.png" --geometry
