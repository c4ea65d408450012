"""TOML parsing for the hardware package: ``tomllib`` (Python 3.11+), imported lazily so that the
rest of :mod:`trunkrs.hardware` still imports on Python 3.10."""

from __future__ import annotations

from typing import Any

from trunkrs.errors import HardwareError


def loads(text: str, error: type[HardwareError], source: str) -> dict[str, Any]:
    """Parse TOML text; raise ``error`` (a HardwareError subclass) naming ``source`` on failure."""
    try:
        import tomllib
    except ModuleNotFoundError:  # pragma: no cover - Python 3.10
        raise error(f"reading {source} needs Python 3.11 or newer (tomllib)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source} is not valid TOML: {exc}") from None
