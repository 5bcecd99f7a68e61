#!/usr/bin/env bash
# Set up and run the tests: bash tools/run-tests.sh [--slow] [pytest args...]
#   default: the fast suite; --slow: every test, the slow-marked ones included (what CI runs).
#   The test files are spread over one pytest process per core (pytest-xdist; a file's tests stay in
#   one process, which keeps its module fixtures shared); add -n 0 to run them in this process.
set -euo pipefail
cd "$(dirname "$0")/.."
EXTRAS=${EXTRAS-ray,study,fast,docs,clients} bash tools/setup.sh   # the Ray backend, the study, the compiled ODE model, the docs and the RL clients tests need their extras
marker=(-m "not slow")
if [ "${1:-}" = "--slow" ]; then marker=(); shift; fi
exec .venv/bin/python -m pytest -n auto --dist loadfile "${marker[@]}" "$@"
