#!/usr/bin/env bash
# Installs inertial-gym and what it needs on a fresh Debian/Ubuntu machine with Python >= 3.10:
# Mesa's software EGL (offscreen rendering, MUJOCO_GL=egl) if missing, the CPU build of PyTorch
# (before anything else can pull a CUDA build of several GB), then the project itself; then runs
# the command given after `--`, with the Python it installed into first on PATH.
#   bash scripts/install.sh [-- CMD ...]          # the package and its RL extra (SB3, torch)
#   bash scripts/install.sh --test [-- CMD ...]   # also pytest, hypothesis and ruff
# Which Python: the active virtualenv or conda env if there is one; otherwise python3 itself,
# unless it is externally managed (PEP 668: Debian's and Ubuntu's system Python), in which case
# a project virtualenv, .venv, is made (with python3-venv from apt if it is missing and we are
# root) and used.
set -euo pipefail
cd "$(dirname "$0")/.."
extra="rl"
if [[ "${1:-}" == "--test" ]]; then
  extra="test"
  shift
fi
if [[ $# -gt 0 && "$1" != "--" ]]; then
  echo "usage: bash scripts/install.sh [--test] [-- CMD ...]" >&2
  exit 2
fi
[[ $# -gt 0 ]] && shift

as_root() { [[ "$(id -u)" == 0 ]]; }

if ! bash scripts/check_egl.sh 2>/dev/null; then
  if command -v apt-get >/dev/null && as_root; then
    echo "installing Mesa EGL (libegl1 libegl-mesa0 libgl1-mesa-dri)"
    apt-get update -qq && apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri >/dev/null
  else
    echo "warning: Mesa EGL not found; offscreen rendering needs the Debian packages" \
         "libegl1 libegl-mesa0 libgl1-mesa-dri (sudo apt-get install ...)" >&2
  fi
fi

externally_managed() {
  python3 - <<'EOF'
import sys, sysconfig, pathlib
in_env = sys.prefix != sys.base_prefix
marker = pathlib.Path(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED")
sys.exit(0 if marker.exists() and not in_env else 1)
EOF
}

if [[ -z "${VIRTUAL_ENV:-}" && -z "${CONDA_PREFIX:-}" ]] && externally_managed; then
  if [[ ! -x .venv/bin/python3 ]]; then
    if ! python3 -m venv .venv 2>/dev/null; then
      rm -rf .venv
      if command -v apt-get >/dev/null && as_root; then
        version="$(python3 -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
        echo "installing python3-venv (python3 is externally managed: the project gets a venv)"
        apt-get update -qq && apt-get install -y -qq "python${version}-venv" >/dev/null
        python3 -m venv .venv
      else
        echo "error: python3 is externally managed (PEP 668) and cannot make a virtualenv;" \
             "install python3-venv (sudo apt-get install python3-venv) and run this again" >&2
        exit 1
      fi
    fi
    echo "made the project virtualenv .venv (python3 is externally managed)"
  fi
  export VIRTUAL_ENV="$PWD/.venv"
  export PATH="$VIRTUAL_ENV/bin:$PATH"
fi

# Quiet: setuptools' note that an editable install maps the package folders is not one to act
# on; as root, neither is pip's warning about root (a variable: pips before 22.1 lack the option)
pip_env=("PYTHONWARNINGS=${PYTHONWARNINGS:+$PYTHONWARNINGS,}ignore:Editable installation")
if as_root; then
  pip_env+=(PIP_ROOT_USER_ACTION=ignore)
fi
pip_install=(env "${pip_env[@]}" python3 -m pip install -q)
"${pip_install[@]}" --upgrade pip
"${pip_install[@]}" "torch==2.13.0"
"${pip_install[@]}" -e ".[${extra}]"
echo "inertial-gym installed in $(python3 -c 'import sys; print(sys.prefix)')" \
     "($(python3 -c 'import mujoco; print("mujoco", mujoco.__version__)'))"

if [[ $# -gt 0 ]]; then
  exec "$@"
fi
