#!/usr/bin/env bash
# The labelling page in a real browser (browser_test.mjs). Exits 77, which CTest reports as
# skipped, only when node or chromium is not installed; scripts/install-deps.sh installs both.
set -euo pipefail
chromium=${PREFMARL_CHROMIUM:-/usr/bin/chromium}
if ! command -v node >/dev/null; then
  echo "SKIPPED: node is not installed (scripts/install-deps.sh installs nodejs)"
  exit 77
fi
if [ ! -x "$chromium" ]; then
  echo "SKIPPED: $chromium is not installed (scripts/install-deps.sh installs chromium)"
  exit 77
fi
PREFMARL_CHROMIUM=$chromium exec node "$(dirname "$0")/browser_test.mjs" "$@"
