"""The numbers the README and docs quote about their figures are those scripts/docs_figures.py
wrote into docs/figures.json, and the cheap ones (Fig. 1) are still what the code gives today.

When a default changes, re-run ``.venv/bin/python scripts/docs_figures.py`` (or ``--only NAME``):
it remakes the figures, rewrites docs/figures.json and every marked number in the docs."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("docs_figures", ROOT / "scripts" / "docs_figures.py")
figures = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(figures)

NUMBERS = json.loads((ROOT / "docs" / "figures.json").read_text(encoding="utf-8"))

# Numbers that must stay quoted (through a marker) where a reader looks for them.
REQUIRED = {
    "README.md": [
        "fig1.first_onset_s",
        "movable_c.distance_mm",
        "movable_c.velocity_deg",
        "pickup.closest_approach_mm",
    ],
    "docs/planner.md": [
        "movable_c.distance_mm",
        "movable_c.velocity_deg",
        "movable_c.simulations",
        "movable_c.placed_radius_m",
    ],
}


def _markers(rel: str) -> list[dict[str, str]]:
    text = (ROOT / rel).read_text(encoding="utf-8")
    return [m.groupdict() for m in figures.MARKER.finditer(text)]


def test_every_quoted_number_matches_figures_json() -> None:
    stale = figures.stale_markers(NUMBERS)
    assert not stale, (
        "quoted numbers that differ from docs/figures.json (re-run "
        "`.venv/bin/python scripts/docs_figures.py`):\n" + "\n".join(stale)
    )


@pytest.mark.parametrize("rel", sorted(REQUIRED))
def test_the_figures_numbers_stay_quoted(rel: str) -> None:
    keys = {m["key"] for m in _markers(rel)}
    missing = [k for k in REQUIRED[rel] if k not in keys]
    assert not missing, f"{rel} no longer quotes {missing} through <!--fig:KEY:FORMAT--> markers"


def test_every_figure_file_exists() -> None:
    files = [f for entry in NUMBERS.values() for f in entry.get("files", [])]
    assert files
    assert all((ROOT / f).is_file() for f in files), [f for f in files if not (ROOT / f).is_file()]


def test_fig1_numbers_are_todays() -> None:
    # Fig. 1 is one simulation: recompute it and compare at the precision each marker quotes.
    import trunkrs

    traj = trunkrs.simulate(trunkrs.load_scenario(ROOT / "examples" / "fig1.toml"))
    onsets = [e for e in traj.events if e.kind == "onset"]
    today = {"fig1": {"first_onset_s": onsets[0].t, "onsets": len(onsets)}}
    checked = 0
    for path in figures.markdown_files():
        for m in figures.MARKER.finditer(path.read_text(encoding="utf-8")):
            if m["key"] in ("fig1.first_onset_s", "fig1.onsets"):
                assert m["text"] == figures.render(today, m["key"], m["fmt"]), (
                    f"{path.name}: {m['key']} quotes {m['text']}, the code gives "
                    f"{figures.render(today, m['key'], m['fmt'])}: re-run scripts/docs_figures.py"
                )
                checked += 1
    assert checked >= 1


def test_markers_are_rewritten_from_the_json(tmp_path, monkeypatch) -> None:
    doc = tmp_path / "README.md"
    doc.write_text("at <!--fig:a.b:.2f-->9.99<!--/fig--> mm, <!--fig:a.c:d-->7<!--/fig--> runs\n")
    monkeypatch.setattr(figures, "markdown_files", lambda: [doc])
    monkeypatch.setattr(figures, "ROOT", tmp_path)
    numbers = {"a": {"b": 1.2345, "c": 12}}
    assert len(figures.stale_markers(numbers)) == 2
    figures.update_markers(numbers)
    assert (
        doc.read_text()
        == "at <!--fig:a.b:.2f-->1.23<!--/fig--> mm, <!--fig:a.c:d-->12<!--/fig--> runs\n"
    )
    assert figures.stale_markers(numbers) == []
