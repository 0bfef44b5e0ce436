#!/usr/bin/env bash
# The main job in its Python form, from a fresh clone: installs the package with its plot
# extra into target/venv-demo (override: SPRINGSAT_DEMO_VENV) and runs `python -m springsat`,
# which prints the paper's table, the stationary motions with their stability and the radial
# threshold, and writes springsat-motion.png in the current directory. Arguments are passed
# on (for example `table --json`).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
venv="${SPRINGSAT_DEMO_VENV:-$root/target/venv-demo}"
if [ ! -x "$venv/bin/python" ]; then
    "${PYTHON:-python3}" -m venv "$venv"
fi
PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install --quiet "$root[plot]"
exec "$venv/bin/python" -m springsat "$@"
