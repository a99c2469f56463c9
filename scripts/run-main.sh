#!/usr/bin/env bash
# The main job (README): install what is missing, build, list the plugins, then run the pipeline
# as far as it exists on configs/quick.yaml, writing everything to runs/main-<time>/:
#   1. play 200 episodes of the scripted heuristic policy into an episode file,
#   2. score them under the three criteria and label them (JSON Lines), render one with evidence,
#   3. train an IPPO policy for a short budget (configs/quick.yaml),
#   4. evaluate the committed base policy (models/base/policy.h5) on 1000 fixed-seed episodes.
# BUILD_DIR (default build) can be set.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j "$(nproc)" --target prefmarl_cli
prefmarl="$build_dir/bin/prefmarl"
out="runs/main-$(date +%Y%m%d-%H%M%S)"
mkdir -p "$out"
criteria=(--evaluator in_circle --evaluator crossing --evaluator assignment)

echo "== plugins"
"$prefmarl" plugins

echo "== 1. rollout: 200 episodes of the heuristic policy"
"$prefmarl" rollout --policy heuristic --episodes 200 --seed 1 --out "$out/heuristic.h5"

echo "== 2. criteria: satisfaction, labels, a rendering with evidence"
"$prefmarl" evaluate --episodes "$out/heuristic.h5" "${criteria[@]}"
"$prefmarl" label --episodes "$out/heuristic.h5" --evaluator crossing --out "$out/crossing.jsonl"
"$prefmarl" render --episodes "$out/heuristic.h5" --index 0 "${criteria[@]}" --out "$out/episode0.svg"

echo "== 3. train: IPPO on configs/quick.yaml"
"$prefmarl" train --config configs/quick.yaml --set runs_dir="$out"

echo "== 4. evaluate: the committed base policy"
"$prefmarl" evaluate --policy models/base/policy.h5 --episodes 1000 --seed 20260000 "${criteria[@]}"

echo "== done: $out (open $out/quick/report.md, $out/quick/learning_curve.svg, $out/episode0.svg)"
