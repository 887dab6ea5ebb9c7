#!/usr/bin/env bash
# The main job: installs what it needs into .venv, then reproduces the paper's comparison
# (Table 1 and Figs. 6-15, with the optimum beside them) on the bundled scenarios, quickly.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup-venv.sh"
cd "$root"
.venv/bin/uavplan reproduce --quick "$@"
