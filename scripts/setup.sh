#!/usr/bin/env bash
# Idempotent set-up: a virtual environment in .venv with trunkrs built in release mode (editable,
# so python/ edits take effect at once) and the test tools. Needs only Rust and Python 3.10+.
# It says what it is doing; the build shows cargo's "Compiling ..." lines as they come.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
say() { printf 'setup.sh: %s\n' "$*"; }

command -v cargo >/dev/null || { say "error: cargo not found; install a Rust toolchain (rustup.rs)" >&2; exit 1; }
python3 -c 'import sys; sys.exit(sys.version_info < (3, 10))' ||
  { say "error: $(python3 -V 2>&1) is too old; trunkrs needs Python >= 3.10" >&2; exit 1; }

if [ ! -x .venv/bin/python ]; then
  say "[1/3] creating the virtual environment .venv ($(python3 -V 2>&1))"
  python3 -m venv .venv
else
  say "[1/3] using the existing virtual environment .venv ($(.venv/bin/python -V 2>&1))"
fi
say "[2/3] installing the build tool maturin"
.venv/bin/python -m pip install -q "maturin>=1.9,<2"
say "[3/3] building the Rust extension (release) and installing trunkrs, editable, with the test"
say "      tools; a first build compiles over 100 crates: 8-9 minutes on 2 cores, seconds after"
# Editable install through maturin's PEP 517 backend: builds the extension with --release. pip's
# -v streams the backend's output (cargo's progress); the sed drops only pip's bookkeeping lines.
.venv/bin/python -m pip install -v -e ".[test]" 2>&1 |
  sed -u -e '/Requirement already satisfied/d' -e '/^ *Running command /d' \
    -e '/^ *Stored in directory/d' -e '/^ *Removing file or directory/d' -e '/^ *Using pip /d'
say "done in $(( $(date +%s) - start )) s. The command line is .venv/bin/trunkrs and the Python"
say "      .venv/bin/python (or run 'source .venv/bin/activate' to put both on PATH)"
