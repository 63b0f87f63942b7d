#!/usr/bin/env bash
# Everything sqfilm needs on a fresh Debian 12 machine: the system libraries (Eigen 3.4, CGAL 5.5,
# a C++ toolchain, Catch2 for the C++ unit tests), then a virtual environment .venv with sqfilm, its test
# dependencies, Sphinx (the API pages) and imageio (sqfilm movie).
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
PKGS="build-essential cmake ninja-build libeigen3-dev libcgal-dev libgmp-dev libmpfr-dev libboost-dev catch2"
if ! python3 -c "import venv, ensurepip" >/dev/null 2>&1; then PKGS="$PKGS python3-venv python3-dev"; fi
missing=""
for p in $PKGS; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
if [ -n "$missing" ]; then
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq $missing
fi

if [ ! -x .venv/bin/python ]; then python3 -m venv .venv; fi
.venv/bin/python -m pip install -q --upgrade pip
# test: the suite's dependencies; docs: Sphinx for the API pages; movie: imageio for sqfilm movie
.venv/bin/python -m pip install -q ".[test,docs,movie]"
