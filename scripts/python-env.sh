#!/usr/bin/env bash
# Make the project's Python environment: .venv with maturin, numpy, pytest, matplotlib, scipy, pandas, dask.distributed and
# FMPy (the FMU tests' importer) from
# PyPI, and the phrod package built from this checkout (release mode) and installed into it.
# Usage: scripts/python-env.sh        then: .venv/bin/python -c "import phrod"
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
    "$PYTHON" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet --no-compile "maturin>=1.9,<2" "numpy>=1.21" pytest matplotlib scipy pandas "dask[distributed]" "fmpy>=0.3.20"
(cd crates/phrod-py && VIRTUAL_ENV="$PWD/../../.venv" ../../.venv/bin/maturin develop --release --quiet)
.venv/bin/python -c "import phrod; print('phrod', phrod.__name__, 'installed in .venv')"
