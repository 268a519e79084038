#!/usr/bin/env bash
# The one install step of uavswarm, shared by `make` (Makefile) and the container image
# (docker/Dockerfile): a virtual environment with the pinned dependencies (requirements.lock)
# and the repository's packages installed editable from src/; every interpreter of the venv then
# pins the numerics that decide a recording's last bits (uav_sim_node.numerics).
#
#   scripts/install.sh VENV [PYTHON]      PYTHON: the interpreter that makes the venv (python3.11 or python3)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
venv=${1:?usage: scripts/install.sh VENV [PYTHON]}
python=${2:-$(command -v python3.11 || command -v python3)}
test -x "$venv/bin/python" || "$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet -r requirements.lock
editable=()
for setup in src/*/setup.py; do editable+=(-e "$(dirname "$setup")"); done
"$venv/bin/python" -m pip install --quiet --no-deps "${editable[@]}"
site_packages=$("$venv/bin/python" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])")
"$venv/bin/python" -c "from uav_sim_node import numerics; print(numerics.pth_line(), end='')" >"$site_packages/uavswarm_numerics.pth"
