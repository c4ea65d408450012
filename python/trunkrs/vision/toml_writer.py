"""A minimal TOML writer for scenario files.

Python's standard library reads TOML (``tomllib``) but cannot write it, and trunkrs avoids a
dependency for the few value types a scenario needs: tables, arrays of tables, strings, booleans,
integers, floats and flat arrays. Integers stay integers and floats always carry a ``.``/exponent,
so the simulator's typed parser sees exactly the intended types.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else _string(k)


def _string(s: str) -> str:
    # JSON escaping is valid TOML basic-string escaping, except DEL which TOML requires escaped.
    return json.dumps(s, ensure_ascii=False).replace("\x7f", "\\u007f")


def value(v: object) -> str:
    """TOML literal of one value (bool, int, float, str or a flat/nested array of these)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)
        return r if any(c in r for c in ".eE") else r + ".0"
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalar
        return value(v.item())
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _is_table_array(v: object) -> bool:
    return isinstance(v, (list, tuple)) and len(v) > 0 and all(isinstance(x, Mapping) for x in v)


def _emit(
    lines: list[str], path: list[str], table: Mapping[str, object], header: str | None
) -> None:
    scalars = [
        (k, v) for k, v in table.items() if not isinstance(v, Mapping) and not _is_table_array(v)
    ]
    if header is not None:
        lines.append(header)
    for k, v in scalars:
        lines.append(f"{_key(k)} = {value(v)}")
    for k, v in table.items():
        sub = [*path, _key(k)]
        if isinstance(v, Mapping):
            lines.append("")
            _emit(lines, sub, v, f"[{'.'.join(sub)}]")
        elif _is_table_array(v):
            for item in v:  # type: ignore[union-attr]
                lines.append("")
                _emit(lines, sub, item, f"[[{'.'.join(sub)}]]")


def dumps(doc: Mapping[str, object], header_comment: str = "") -> str:
    """Serialise a mapping as a TOML document (keys in insertion order)."""
    lines: list[str] = [f"# {c}" if c else "#" for c in header_comment.splitlines()]
    _emit(lines, [], doc, None)
    text = "\n".join(lines).lstrip("\n")
    return text + "\n"
