#!/usr/bin/env bash
# The quick Python tier: a venv kept between runs (target/venv-fast, override with
# SPRINGSAT_FAST_VENV), the extension rebuilt incrementally with `maturin develop --profile
# fast`, then pytest on the tests not marked slow. Extra arguments go to pytest, for example
# `scripts/test-fast.sh tests/test_simulate.py -k events`.
set -euo pipefail
cd "$(dirname "$0")/.."

venv="${SPRINGSAT_FAST_VENV:-target/venv-fast}"
python="${PYTHON:-python3}"
export PIP_DISABLE_PIP_VERSION_CHECK=1
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet -c constraints.txt maturin \
        pytest pytest-timeout numpy scipy hypothesis matplotlib tqdm xarray pandas zarr \
        "dask[distributed]" ruff
fi
py="$(cd "$venv" && pwd)/bin/python"
VIRTUAL_ENV="$(cd "$venv" && pwd)" "$venv/bin/maturin" develop --quiet --profile fast
"$py" -m pytest -q -x -m "not slow" "${@:-tests}"
