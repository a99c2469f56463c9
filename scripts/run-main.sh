#!/usr/bin/env bash
# The main job (README): install what is missing, build, list the plugins, then reproduce the
# paper's pipeline on small budgets (configs/reproduce/quick.yaml, about 5 minutes on 2 cores after the build) from
# the committed base policy: a labelled dataset, reward models at both feedback levels and under
# label noise, fine-tuning per criterion, the lambda sweep and the correlation table, written to
# runs/main-<time>/ with report.md holding every table and figure beside the paper's numbers.
# Running it again with the same folder (OUT=runs/main-...) continues an interrupted run.
# BUILD_DIR (default build) and OUT can be set.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j "$(nproc)" --target prefmarl_cli prefmarl_all_plugins
prefmarl="$build_dir/bin/prefmarl"
out=${OUT:-"runs/main-$(date +%Y%m%d-%H%M%S)"}

echo "== plugins"
"$prefmarl" plugins

echo "== reproduce: configs/reproduce/quick.yaml into $out"
"$prefmarl" reproduce --config configs/reproduce/quick.yaml --out "$out"

echo "== done: open $out/report.md"
