#!/usr/bin/env bash
# Installs the Debian 12 packages sphstream needs, only those that are missing (run as root).
# Usage: scripts/install_deps.sh [--bench]   (--bench adds SPLASH and yt for the peer comparisons)
set -euo pipefail
packages=(
  build-essential cmake pkg-config git
  libhdf5-dev libtbb-dev libglm-dev libzstd-dev libpng-dev
  libcli11-dev nlohmann-json3-dev libfmt-dev
  libepoxy-dev libegl-dev libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1
  libglfw3-dev libstb-dev xvfb xauth  # `sphstream view` (window, HUD text), its tests under Xvfb
  libgtest-dev libgmock-dev libbenchmark-dev
  clang-14 libclang-rt-14-dev  # the ASan/UBSan suite and the libFuzzer targets (scripts/fuzz.sh)
  # The Python module (python/, `import sphstream`), its pytest suite, `pip install .`
  python3 python3-dev pybind11-dev python3-numpy python3-h5py python3-pytest python3-setuptools
  python3-pip python3-venv
  python3-matplotlib python3-jsonschema  # bench/run.sh's plots, its schema test
)
if [[ "${1:-}" == "--bench" ]]; then packages+=(splash python3-yt hyperfine); fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "installing: ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
