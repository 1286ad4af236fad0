#!/usr/bin/env bash
# Debian's packages that the tests use where they can: Chromium, for the report's print check
# (crates/phrod-cli/tests/browser.rs: the report printed to PDF and photographed headless, as a
# reader would see it), and libzstd-dev with pkg-config, so that the FMU import check's zip
# crate links the system's zstd instead of compiling it (39 of its 49 s of build on 2 cores;
# scripts/test.sh uses it when pkg-config finds it). Needs root and Debian's archive; without
# them each is left out, and said: the print check is then skipped, zstd compiled.
# Usage: scripts/system-packages.sh; then `command -v chromium` says whether the check can run.
set -euo pipefail
missing=()
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
command -v pkg-config >/dev/null 2>&1 || missing+=(pkg-config)
pkg-config --exists libzstd 2>/dev/null || missing+=(libzstd-dev)
if [ ${#missing[@]} -eq 0 ]; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "system-packages: no root or no apt-get, not installed: ${missing[*]}" >&2
    exit 0
fi
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null ||
    echo "system-packages: could not install ${missing[*]}" >&2
