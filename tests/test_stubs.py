"""The shipped type stubs of the compiled core match the module that was built.

mypy's stubtest imports ``trunkrs._core`` and compares every name, signature, property and class
flag with ``python/trunkrs/_core.pyi``; a binding added or changed without its stub fails here.
"""

import subprocess
import sys


def test_core_stubs_match_the_compiled_module() -> None:
    run = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "trunkrs._core"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stdout + run.stderr
    assert "Success" in run.stdout
