#!/usr/bin/env bash
# The main job (README): install what is missing, build, list the plugins and run the pipeline
# on configs/quick.yaml into runs/quick/. BUILD_DIR (default build) can be set.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
build_dir=${BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build_dir" -j "$(nproc)" --target prefmarl_cli
prefmarl="$build_dir/bin/prefmarl"
"$prefmarl" plugins
