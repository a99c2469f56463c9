#!/usr/bin/env bash
# Installs the Debian packages prefmarl builds and tests with, and the node packages of the
# labelling page's browser test (package-lock.json). Idempotent: when everything is already
# present it prints nothing and exits 0. Run as root (or with sudo) on Debian 12.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libceres-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev
  nlohmann-json3-dev libhdf5-dev hdf5-tools
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-h5py python3-numpy
  # The Python package (python/, PREFMARL_WITH_PYTHON) and its tests (tests/python, run by ctest).
  pybind11-dev python3-dev python3-pytest
  libcpp-httplib-dev chromium
  # OpenBLAS's pthread build, which becomes libblas.so.3 (its update-alternatives priority is the
  # highest): its thread pool starts when the library loads, before main, as on machines that
  # have it beside python3-torch or numpy, so the suite checks that label-server still stops
  # cleanly on SIGTERM there. The suite takes as long with it as with the reference BLAS.
  libopenblas0-pthread
  # The sanitizer build and the fuzz targets (scripts/sanitize.sh, scripts/fuzz.sh): clang with its
  # sanitizer and libFuzzer runtimes, and llvm-symbolizer for the reports' stack traces.
  clang libclang-rt-14-dev llvm
  # Open MPI: optional for the build (PREFMARL_WITH_MPI), installed so CI runs the MPI tests.
  libopenmpi-dev openmpi-bin
)
# node and npm are taken from wherever they are installed (Debian's nodejs and npm when neither
# is): a node from another source brings its own npm, which Debian's npm package would conflict with.
command -v node >/dev/null || packages+=(nodejs)
command -v npm >/dev/null || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "install-deps: installing ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# playwright-core at the version of package-lock.json; it drives Debian's /usr/bin/chromium, so
# no browser is downloaded.
cd "$(dirname "$0")/.."
wanted=$(node -p "require('./package-lock.json').packages['node_modules/playwright-core'].version")
present=$(node -p "try { require('./node_modules/playwright-core/package.json').version } catch { '' }")
if [ "$wanted" != "$present" ]; then
  echo "install-deps: npm ci (playwright-core $wanted)"
  PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error >/dev/null
fi
