#!/usr/bin/env bash
# Every test of the project, as the README gives it: the Rust tests (cargo test), the FMU
# import check in an importer we did not write (crates/fmu-import-check, its own lock file),
# then the project's Python environment (.venv, scripts/python-env.sh) and the Python
# package's tests (pytest). The environment's PyPI packages are installed while the FMU check
# builds (a download beside a build of small crates; beside the workspace's build, CI measured
# that build at 267 and 273 s against 215 s without); the phrod package is built after, from
# the Rust tests' artifacts.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace
log="$(mktemp -t phrod-python-packages.XXXXXX)"
scripts/python-env.sh packages >"$log" 2>&1 &
packages=$!
trap 'kill "$packages" 2>/dev/null || true; rm -f "$log"' EXIT
# (the system's zstd where pkg-config finds it: compiling zstd is most of this build)
if pkg-config --exists libzstd 2>/dev/null; then export ZSTD_SYS_USE_PKG_CONFIG=1; fi
cargo test --release --manifest-path crates/fmu-import-check/Cargo.toml
if ! wait "$packages"; then
    cat "$log" >&2
    echo "test.sh: the Python environment's packages did not install (above)" >&2
    exit 1
fi
scripts/python-env.sh phrod
.venv/bin/python -m pytest -q crates/phrod-py/tests
