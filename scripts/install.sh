#!/usr/bin/env bash
# The one install step of uavswarm, shared by `make` (Makefile) and the container image
# (docker/Dockerfile): a virtual environment with the pinned dependencies (requirements.lock)
# and the repository's packages installed editable from src/.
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
