#!/usr/bin/env bash
# Sets up (tools/setup.sh), then runs the C/C++ tests (ctest) and the Python
# tests (pytest; slow and full-DEM tests excluded: add `-m slow` etc. to run them).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake -S . -B build/ctest -DCMAKE_BUILD_TYPE=Release -DINFILLJOINT_BUILD_TESTS=ON >/dev/null
cmake --build build/ctest -j2
ctest --test-dir build/ctest --output-on-failure
.venv/bin/python -m pytest -q "$@"
