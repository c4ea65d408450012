"""Every sub-command's ``--help``: formats, has no literal "%%", explains every argument and shows
the default of every option that has one (the value itself, where it is a number)."""

from __future__ import annotations

import argparse
import re

import pytest
from trunkrs.cli import build_parser
from trunkrs.cli.cmd_identify import _ChangedLines

_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
_FLAGS = (
    argparse._HelpAction,
    argparse._StoreTrueAction,
    argparse._StoreFalseAction,
    argparse._StoreConstAction,
    argparse._VersionAction,
)


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


SUBCOMMANDS = _subparsers()


def _arguments(name: str) -> list[argparse.Action]:
    return [a for a in SUBCOMMANDS[name]._actions if not isinstance(a, _FLAGS)]


def _label(a: argparse.Action) -> str:
    return "/".join(a.option_strings) or a.dest


def test_every_subcommand_is_found() -> None:
    # Discovery must not silently lose commands (a module that fails to import would).
    assert {"simulate", "plan", "plan-obstacles", "map", "identify", "robustness"} <= set(
        SUBCOMMANDS
    )


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_help_has_no_literal_percent_escapes(name: str) -> None:
    text = SUBCOMMANDS[name].format_help()
    assert "%%" not in text, f"`trunkrs {name} --help` shows a literal %%"


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_argument_is_explained(name: str) -> None:
    missing = [_label(a) for a in _arguments(name) if not a.help]
    assert not missing, f"`trunkrs {name}`: no help for {missing}"


def _mentions_number(help_text: str, value: float) -> bool:
    return any(
        abs(float(m) - value) <= 1e-12 * max(1.0, abs(value))
        for m in _NUMBER.findall(help_text.replace("_", ""))
    )


@pytest.mark.parametrize("name", sorted(SUBCOMMANDS))
def test_every_default_is_shown(name: str) -> None:
    hidden = []
    for a in _arguments(name):
        if a.default in (None, argparse.SUPPRESS):
            continue
        text = a.help % {"default": a.default} if "%(default)" in a.help else a.help
        if "default" not in text.lower():
            hidden.append(f"{_label(a)} (default {a.default!r})")
        elif (
            isinstance(a.default, int | float)
            and not isinstance(a.default, bool)
            and not _mentions_number(text, float(a.default))
        ):
            hidden.append(f"{_label(a)} (help gives another number than {a.default!r})")
    assert not hidden, f"`trunkrs {name} --help` hides defaults: {hidden}"


def test_identify_usage_names_both_forms() -> None:
    usage = SUBCOMMANDS["identify"].format_usage()
    assert "RUN_DIR|SCENARIO [TRACK.csv]" in usage, usage
    args = SUBCOMMANDS["identify"].parse_args(["scene.toml", "track.csv"])
    assert (str(args.source), str(args.track)) == ("scene.toml", "track.csv")


def test_plan_obstacles_help_says_only_movable_ones_are_planned() -> None:
    text = " ".join(SUBCOMMANDS["plan-obstacles"].format_help().split())
    assert "movable = true" in text
    assert "avoid = true" in text


def test_identify_progress_drops_repeated_points() -> None:
    out: list[str] = []
    say = _ChangedLines(out.append)
    for line in [
        "  damping=0.005: RMS 12.260 mm",
        "  damping=0.0049819: RMS 6.998 mm",
        "  damping=0.0049818: RMS 6.998 mm",
        "  damping=0.0049818: RMS 6.998 mm",
        "  damping=0.0049, mass=0.03: RMS 6.998 mm",  # another shape: always printed
        "  damping=0.0049, mass=0.03: RMS 6.990 mm",  # 0.1 % apart: printed
    ]:
        say(line)
    say.flush()
    assert out == [
        "  damping=0.005: RMS 12.260 mm",
        "  damping=0.0049819: RMS 6.998 mm",
        "  (2 more at the same point)",
        "  damping=0.0049, mass=0.03: RMS 6.998 mm",
        "  damping=0.0049, mass=0.03: RMS 6.990 mm",
    ]
