#!/usr/bin/env bash
# The whole test suite: installs what it needs into .venv (and Debian's chromium for the
# browser-viewer test, when it is missing and apt-get can run, saying why when that fails),
# then lints and runs pytest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup-venv.sh"
# Without chromium the viewer tests skip, except with CI=true, where they fail (conftest.py).
if ! command -v chromium >/dev/null 2>&1; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    echo "installing Debian's chromium for the viewer test" >&2
    log="$(mktemp)"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } \
        >"$log" 2>&1; then
      echo "chromium could not be installed; apt-get said (last lines):" >&2
      tail -n 5 "$log" | sed 's/^/  /' >&2
    fi
    rm -f "$log"
  else
    echo "chromium is missing and cannot be installed here (needs apt-get as root)" >&2
  fi
  if ! command -v chromium >/dev/null 2>&1; then
    echo "the browser viewer tests will $([ "${CI:-}" = true ] && echo fail || echo skip)" >&2
  fi
fi
cd "$root"
.venv/bin/ruff check src tests benchmarks
.venv/bin/python -m pytest "$@"
