#!/usr/bin/env bash
# Runs the whole test suite from nothing: the Rust crates (unit, integration and doc
# tests), then the Python package — built by maturin into a wheel, installed with pip in
# a fresh virtual environment — under pytest.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust: cargo test (core, CLI, cross-crate suite)"
# The Python crate is tested through pytest below: as a cdylib for CPython it is built by
# maturin, not linked into a cargo test binary.
cargo test --workspace --exclude aeromanip-py

echo "== Rust: release CLI (the Python tests compare against it)"
cargo build --release -p aeromanip-cli

echo "== Python: fresh virtual environment, wheel built by maturin, pytest"
venv=target/test-venv
rm -rf "$venv"
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet -r tests/python/requirements.txt
"$venv/bin/python" -m pip install --quiet .
# Run from the tests folder so `import aeromanip` finds the installed wheel, not ./python.
(cd tests/python && "../../$venv/bin/python" -m pytest -q)
