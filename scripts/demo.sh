#!/usr/bin/env bash
# The main job on the bundled default: a simulated 20 s scene (five people
# entering, walking, gesturing and leaving, with detector-like noise) is
# written by `mocapd sim`, fitted by `mocapd fit` with configs/example.toml,
# and scored against its ground truth. No camera or broker needed.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
B=target/release/mocapd
D=target/demo
mkdir -p "$D"
"$B" sim --scenario walk --seed 1 --detections "$D/walk.detections.jsonl" \
    --truth "$D/walk.truth.jsonl" --config "$D/walk.camera.toml"
"$B" -v fit --config configs/example.toml --detections "$D/walk.detections.jsonl" \
    --out "$D/walk.poses.jsonl"
echo "poses written to $D/walk.poses.jsonl ($(wc -l < "$D/walk.poses.jsonl") frames); frame 300:"
sed -n 301p "$D/walk.poses.jsonl" | cut -c1-400
echo
echo "accuracy against the scene's ground truth:"
"$B" eval --config configs/example.toml --truth "$D/walk.truth.jsonl" --poses "$D/walk.poses.jsonl"
