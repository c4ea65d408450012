"""Building the command line's parser loads neither OpenCV nor the drive session: a `trunkrs
plan` or `simulate` does not pay for the vision and hardware commands it does not run, and
`trunkrs.vision` / `trunkrs.hardware` still give every name they list."""

from __future__ import annotations

import subprocess
import sys

import pytest


def _loaded_after(code: str) -> set[str]:
    probe = f"{code}\nimport sys\nprint(' '.join(sorted(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    return set(out.stdout.split())


def test_the_parser_loads_no_vision_or_drive_module() -> None:
    loaded = _loaded_after("import trunkrs.cli as c\nc.build_parser()")
    assert "cv2" not in loaded
    assert "trunkrs.vision.calibration" not in loaded
    assert "trunkrs.hardware.session" not in loaded and "serial" not in loaded


@pytest.mark.parametrize("package", ["trunkrs.vision", "trunkrs.hardware"])
def test_every_listed_name_resolves(package: str) -> None:
    module = __import__(package, fromlist=["__all__"])
    for name in module.__all__:
        assert getattr(module, name) is not None, name
        assert name in dir(module)
    with pytest.raises(AttributeError, match="no_such_name"):
        module.no_such_name  # noqa: B018
