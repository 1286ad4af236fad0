#!/usr/bin/env bash
# Install Debian's Chromium for the report's print check (crates/phrod-cli/tests/browser.rs):
# the report printed to PDF and photographed headless, as a reader would see it. Needs root
# and Debian's package archive; without them the check is skipped (and says so).
# Usage: scripts/browser-env.sh && export PHROD_REQUIRE_BROWSER=1
set -euo pipefail
if command -v chromium >/dev/null 2>&1; then
    exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null 2>&1; then
    echo "browser-env: no root or no apt-get: the report's print check will be skipped" >&2
    exit 1
fi
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
command -v chromium
