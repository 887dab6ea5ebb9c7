#!/usr/bin/env bash
# Create .venv inside this repository (if missing), install uavplan with its test extras (every
# optional extra with them) and compile its kernels into numba's cache once (uavplan prepare).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="$root/.venv"
stamp="$venv/.installed-$(sha1sum "$root/pyproject.toml" | cut -c1-12)"
if [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv"
fi
if [ ! -f "$stamp" ]; then
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  "$venv/bin/python" -m pip install --quiet -e "$root[test]"
  "$venv/bin/uavplan" prepare
  rm -f "$venv"/.installed-*
  touch "$stamp"
fi
