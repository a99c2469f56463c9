#!/usr/bin/env bash
# usage: build_example.sh <example source> <build dir> <prefmarl build dir> <c++ compiler> <prefmarl cli>
set -euo pipefail
src=$1 build=$2 prefmarl_build=$3 cxx=$4 cli=$5
cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER="$cxx" -Dprefmarl_DIR="$prefmarl_build" >/dev/null
cmake --build "$build" >/dev/null
test -f "$build/plugins/prefmarl_survivor.so"
listing=$(PREFMARL_PLUGIN_PATH="$build/plugins" "$cli" plugins)
echo "$listing"
grep -q "survivor - Good iff the pursuer is alive" <<<"$listing"
grep -q "$build/plugins/prefmarl_survivor.so" <<<"$listing"
PREFMARL_PLUGIN_PATH="$build/plugins" "$cli" describe evaluator survivor | grep -q "min_engagements: int = 0"
