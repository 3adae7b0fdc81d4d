#!/usr/bin/env bash
# Sets up and runs every test of mko: the Rust workspace, then the Python package in a fresh
# virtual environment. Needs only Rust (cargo) and Python 3.9+ with pip and venv.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests"
cargo test --locked

if [ -f pyproject.toml ]; then
  echo "== Python tests"
  venv=.venv-test
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  # opensim and ezc3d: the peers whose file formats the interoperability tests check against
  "$venv/bin/python" -m pip install --quiet . pytest numpy mypy opensim ezc3d
  "$venv/bin/python" -m pytest -q tests/python
fi
