#!/usr/bin/env bash
# All the tests: the Rust workspace (cargo, release mode) and the Python package (pytest in the
# project's own virtual environment, which scripts/python-env.sh makes).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace
scripts/python-env.sh
.venv/bin/python -m pytest -q crates/phrod-py/tests
