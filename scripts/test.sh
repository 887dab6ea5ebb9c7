#!/usr/bin/env bash
# The whole test suite: installs what it needs into .venv (and Debian's chromium for the
# browser-viewer test, when it is missing and apt-get can run), then lints and runs pytest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup-venv.sh"
if ! command -v chromium >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 \
    && [ "$(id -u)" = 0 ]; then
  echo "installing Debian's chromium for the viewer test" >&2
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } \
    >/dev/null 2>&1 || echo "chromium could not be installed: the viewer test will skip" >&2
fi
cd "$root"
.venv/bin/ruff check src tests benchmarks
.venv/bin/python -m pytest "$@"
