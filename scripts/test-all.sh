#!/usr/bin/env bash
# Sets up and runs every test of mko: the Rust workspace, then the Python package in a virtual
# environment (.venv-test, made if missing) with the wheel just built. Needs Rust (cargo) and
# Python 3.9+ with pip and venv; the HTML reports' browser tests need Chromium at
# /usr/bin/chromium, installed here from Debian when missing.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests"
cargo test --locked
echo "== API documentation (no broken links)"
RUSTDOCFLAGS="-D warnings" cargo doc --locked --quiet -p mko-core --no-deps

if [ -f pyproject.toml ]; then
  if [ ! -x /usr/bin/chromium ]; then
    echo "== Installing Chromium (Debian's package) for the report's browser tests"
    if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
    $sudo apt-get update -qq
    $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  fi
  echo "== Python tests"
  venv=.venv-test
  python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --upgrade pip
  # the wheel as the README builds it (abi3: one wheel for every CPython from 3.9), installed
  # into the fresh environment
  rm -f dist/mko-*.whl
  "$venv/bin/python" -m pip wheel --quiet --no-deps . -w dist
  wheel=$(ls dist/mko-*-abi3-*.whl)
  # opensim and ezc3d: the peers whose file formats the interoperability tests check against;
  # playwright: drives Debian's Chromium in the report tests (it downloads no browser of its
  # own here); matplotlib: Result.plot (the package's optional 'plot' extra); dask[distributed]:
  # mko.dask on a LocalCluster (the 'dask' extra); pandas: Result.to_dataframe (the 'pandas' extra)
  "$venv/bin/python" -m pip install --quiet "$wheel" pytest numpy mypy opensim ezc3d playwright matplotlib "dask[distributed]" pandas
  # a venv kept from an earlier run holds an mko of the same version, which pip would keep: the
  # wheel just built replaces it
  "$venv/bin/python" -m pip install --quiet --force-reinstall --no-deps "$wheel"
  "$venv/bin/python" -m pytest -q tests/python
fi
