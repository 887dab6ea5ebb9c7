#!/usr/bin/env bash
# The main job: installs what it needs into .venv, then scores the bundled shortest path of
# paper set 1 with the one evaluator.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup-venv.sh"
cd "$root"
.venv/bin/uavplan evaluate paper-set1-mixed src/uavplan/data/paths/paper-set1-mixed-shortest.json "$@"
