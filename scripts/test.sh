#!/usr/bin/env bash
# The whole test suite: Rust (workspace) then Python. Run scripts/setup.sh first (the README's test
# command does both).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --workspace
.venv/bin/python -m pytest -q
