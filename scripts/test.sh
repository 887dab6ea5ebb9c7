#!/usr/bin/env bash
# The whole test suite: installs what it needs into .venv, then lints and runs pytest.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup-venv.sh"
cd "$root"
.venv/bin/ruff check src tests benchmarks
.venv/bin/python -m pytest "$@"
