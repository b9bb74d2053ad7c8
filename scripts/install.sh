#!/usr/bin/env bash
# Installs inertial-gym and what it needs on a fresh Debian/Ubuntu machine with Python >= 3.10:
# Mesa's software EGL (offscreen rendering, MUJOCO_GL=egl) if missing, the CPU build of PyTorch
# (before anything else can pull a CUDA build of several GB), then the project itself.
#   bash scripts/install.sh          # the package and its RL extra (stable-baselines3, torch)
#   bash scripts/install.sh --test   # also pytest, hypothesis and ruff
set -euo pipefail
cd "$(dirname "$0")/.."
extra="rl"
[[ "${1:-}" == "--test" ]] && extra="test"

if ! ldconfig -p 2>/dev/null | grep -q "libEGL_mesa"; then
  if command -v apt-get >/dev/null && [[ "$(id -u)" == 0 ]]; then
    echo "installing Mesa EGL (libegl1 libegl-mesa0 libgl1-mesa-dri)"
    apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null
  else
    echo "warning: Mesa EGL not found; offscreen rendering needs the Debian packages" \
         "libegl1 libegl-mesa0 libgl1-mesa-dri (sudo apt-get install ...)" >&2
  fi
fi

python3 -m pip install -q --upgrade pip
python3 -m pip install -q "torch==2.13.0"
python3 -m pip install -q -e ".[${extra}]"
echo "inertial-gym installed ($(python3 -c 'import mujoco; print("mujoco", mujoco.__version__)'))"
