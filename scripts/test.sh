#!/usr/bin/env bash
# The whole test suite, after scripts/install.sh: the C++ unit tests (Catch2, through ctest) and the
# Python suite on every core (pytest-xdist), against the package installed in .venv, then the API
# pages (Sphinx, warnings as errors).
set -euo pipefail
cd "$(dirname "$0")/.."
# The C++ tests only (no Python module, no benchmarks): the wheel in .venv is what pytest tests.
cmake -S . -B build/ctest -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DSQFILM_BUILD_PYTHON=OFF -DSQFILM_BUILD_BENCH=OFF -DSQFILM_BUILD_TESTS=ON > /dev/null
cmake --build build/ctest -j "$(nproc)"
ctest --test-dir build/ctest --output-on-failure
# worksteal: a worker that runs out of tests takes pending ones from the other (the suite has
# tests of 1 ms and of 80 s; the default schedule can leave one worker alone at the end)
.venv/bin/python -m pytest -q -p no:cacheprovider -n auto --dist worksteal "$@"
# the API pages, warnings as errors
.venv/bin/python -m sphinx -q -W -b html docs/api docs/_build/html
