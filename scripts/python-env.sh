#!/usr/bin/env bash
# Make the project's Python environment: .venv with maturin, numpy, pytest, matplotlib, scipy,
# pandas, dask.distributed and FMPy (the FMU tests' importer) from PyPI, and the phrod package
# built from this checkout (release mode) and installed into it.
# Usage: scripts/python-env.sh [packages|phrod]     then: .venv/bin/python -c "import phrod"
#   packages: only the environment and its PyPI packages; phrod: only the phrod build (into an
#   environment that has them); neither: both.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-python3}"
part="${1:-all}"
case "$part" in
    all | packages | phrod) ;;
    *) echo "python-env.sh: unknown part '$part' (expected 'packages', 'phrod' or nothing)" >&2; exit 2 ;;
esac
if [ "$part" != phrod ]; then
    if [ ! -x .venv/bin/python ]; then
        "$PYTHON" -m venv .venv
    fi
    .venv/bin/python -m pip install --quiet --upgrade pip
    # (--no-compile: Python compiles what it imports; byte-compiling every package took 25 of
    # the install's 43 s on a fresh environment)
    .venv/bin/python -m pip install --quiet --no-compile "maturin>=1.9,<2" "numpy>=1.21" pytest matplotlib scipy pandas "dask[distributed]" "fmpy>=0.3.20"
fi
if [ "$part" != packages ]; then
    (cd crates/phrod-py && VIRTUAL_ENV="$PWD/../../.venv" ../../.venv/bin/maturin develop --release --quiet)
    .venv/bin/python -c "import phrod; print('phrod', phrod.__name__, 'installed in .venv')"
fi
