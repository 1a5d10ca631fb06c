#!/usr/bin/env bash
# Installs dsrl's Debian packages (when run as root or with sudo) and builds build/dsrl.
set -euo pipefail
cd "$(dirname "$0")/.."
packages=(build-essential cmake g++ libeigen3-dev libtomlplusplus-dev libcli11-dev libfmt-dev
          nlohmann-json3-dev libmuparser-dev libgtest-dev libgmock-dev libbenchmark-dev
          gnuplot-nox clang libclang-rt-14-dev libonnx-dev libprotobuf-dev python3-onnx python3-numpy
          pybind11-dev python3-dev python3-pytest
          slurm-wlm munge parallel libnlopt-dev)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
jobs=${DSRL_JOBS:-$(nproc)}
# The Python module (docs/PYTHON.md) goes where /usr/bin/python3 finds it: the system's
# site-packages as root, the user's otherwise.
python_dir=()
if [ "$(id -u)" -ne 0 ] && [ -x /usr/bin/python3 ]; then
  python_dir=(-DDSRL_PYTHON_INSTALL_DIR="$(/usr/bin/python3 -m site --user-site)")
fi
# ccache, where installed, makes a rebuild of an unchanged tree (a fresh clone on the same machine)
# take seconds; the build is the same without it.
launcher=()
if command -v ccache >/dev/null 2>&1; then launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache); fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${python_dir[@]}" "${launcher[@]}"
cmake --build build -j"$jobs"
if [ -f build/python/dsrl/__init__.py ]; then
  cmake --install build --component python
  # A python3 of the same version ahead on PATH (pyenv, a venv) that cannot import numpy gets a
  # .pth file appending Debian's packages (numpy, dsrl) to its path, after its own.
  path_python=$(command -v python3 || true)
  if [ -n "$path_python" ] && [ "$(readlink -f "$path_python")" != "$(readlink -f /usr/bin/python3)" ] &&
     [ "$("$path_python" -c 'import sys; print(sys.version_info[:2])' 2>/dev/null)" = \
       "$(/usr/bin/python3 -c 'import sys; print(sys.version_info[:2])')" ] &&
     ! "$path_python" -c 'import numpy' 2>/dev/null; then
    site=$("$path_python" -c 'import site; print(site.getsitepackages()[0])')
    /usr/bin/python3 -c 'import dsrl, numpy, os
for d in dict.fromkeys(os.path.dirname(os.path.dirname(m.__file__)) for m in (dsrl, numpy)): print(d)' \
      > "$site/dsrl-debian-packages.pth"
    echo "setup: $path_python reads Debian's packages through $site/dsrl-debian-packages.pth"
  fi
fi
# Microsoft's ONNX Runtime from the npm registry, a second reader of the exported controllers for
# the tests (scripts/test.sh points them at it). Its postinstall would fetch GPU parts from
# elsewhere; the CPU library ships in the package. Without npm, those tests skip.
ort_dir=.cache/onnxruntime-node
if command -v npm >/dev/null 2>&1 && [ ! -d "$ort_dir/node_modules/onnxruntime-node" ]; then
  mkdir -p "$ort_dir"
  (cd "$ort_dir" && npm install --ignore-scripts --no-audit --no-fund --silent onnxruntime-node@1.30.0) ||
    echo "setup: onnxruntime-node did not install; the ONNX Runtime tests will skip"
fi
# The main job once, on a built-in task (DSRL_SKIP_FIRST_RUN=1 skips it).
if [ "${DSRL_SKIP_FIRST_RUN:-0}" != 1 ]; then bash scripts/first_run.sh; fi
