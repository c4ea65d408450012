#!/usr/bin/env bash
# Idempotent set-up: a virtual environment in .venv with trunkrs built in release mode (editable,
# so python/ edits take effect at once) and the test tools. Needs only Rust and Python 3.10+.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install -q "maturin>=1.9,<2"
# Editable install through maturin's PEP 517 backend: builds the extension with --release.
.venv/bin/python -m pip install -q -e ".[test]"
