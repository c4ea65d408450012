"""Make the README's and docs' figures, and the numbers quoted about them, in one run.

    .venv/bin/python scripts/docs_figures.py                 # every figure, then update the docs
    .venv/bin/python scripts/docs_figures.py --only fig1     # one figure (the others' numbers stay)
    .venv/bin/python scripts/docs_figures.py --check         # only list the stale quoted numbers

Each figure writes its PNG (or GIF) under docs/ and its numbers into docs/figures.json. A number
the docs quote sits between two (invisible) markers, ``<!--fig:KEY:FORMAT-->1.14<!--/fig-->``
(KEY a path into figures.json, FORMAT a Python format spec); after the figures are made, the
script rewrites every marked number from the JSON, so re-running it after a change of defaults
updates the docs.
``tests/docs/test_figures.py`` checks that every marked number matches the JSON, recomputes the
cheap ones (Fig. 1) and asks that the numbers below stay quoted.

Figures: ``fig1`` (``trunkrs simulate --plot`` and ``trunkrs animate`` on examples/fig1.toml),
``map_fig4`` (``trunkrs map`` on examples/fig4.toml, 41 × 41), ``movable_c`` (``trunkrs
plan-obstacles`` on examples/movable_c.toml, the paper's Fig. 9 case), ``pickup`` (``trunkrs
pickup --twin``, its Fig. 13 comparison, and ``trunkrs identify``). All are deterministic: the
GA's seeds are the scenario files', the twin runs on its deterministic clock.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
JSON_PATH = DOCS / "figures.json"
MARKER = re.compile(r"<!--fig:(?P<key>[\w.\[\]]+):(?P<fmt>[^>]*?)-->(?P<text>.*?)<!--/fig-->")


def markdown_files() -> list[Path]:
    """The files whose marked numbers this script keeps up to date."""
    return [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]


def lookup(numbers: dict[str, Any], key: str) -> Any:
    """``numbers["a"]["b"]`` for the key ``a.b``; KeyError naming the key when absent."""
    value: Any = numbers
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            raise KeyError(f"{key} (no {part!r} in figures.json)")
        value = value[part]
    return value


def render(numbers: dict[str, Any], key: str, fmt: str) -> str:
    """The text a marker with this key and format must hold."""
    return format(lookup(numbers, key), fmt)


def stale_markers(numbers: dict[str, Any]) -> list[str]:
    """Every marked number that differs from figures.json, as 'file:line: key: has X, JSON Y'."""
    out = []
    for path in markdown_files():
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for m in MARKER.finditer(line):
                try:
                    want = render(numbers, m["key"], m["fmt"])
                except (KeyError, ValueError) as exc:
                    out.append(f"{path.relative_to(ROOT)}:{n}: {exc}")
                    continue
                if m["text"] != want:
                    rel = path.relative_to(ROOT)
                    out.append(f"{rel}:{n}: {m['key']}: has {m['text']!r}, figures.json {want!r}")
    return out


def update_markers(numbers: dict[str, Any]) -> list[str]:
    """Rewrite every marked number from ``numbers``; returns the files changed."""
    changed = []
    for path in markdown_files():
        text = path.read_text(encoding="utf-8")

        def sub(m: re.Match[str]) -> str:
            value = render(numbers, m["key"], m["fmt"])
            return f"<!--fig:{m['key']}:{m['fmt']}-->{value}<!--/fig-->"

        new = MARKER.sub(sub, text)
        if new != text:
            path.write_text(new, encoding="utf-8")
            changed.append(str(path.relative_to(ROOT)))
    return changed


# ---- the figures ------------------------------------------------------------------------------


def fig1(threads: int | None) -> dict[str, Any]:
    """README's Fig. 1 picture and animation: the chain strikes the obstacle and wraps round it."""
    import trunkrs
    from trunkrs.plots import animate_trajectory, plot_trajectory

    sc = trunkrs.load_scenario(ROOT / "examples" / "fig1.toml")
    traj = trunkrs.simulate(sc)
    plot_trajectory(traj, sc.obstacles, DOCS / "fig1.png", snapshots=8)
    (DOCS / "img").mkdir(exist_ok=True)
    animate_trajectory(
        traj.t,
        traj.joints,
        sc.obstacles,
        DOCS / "img" / "fig1.gif",
        speed=0.25,
        dpi=60,
        n_contacts=traj.n_contacts,
    )
    onsets = [e for e in traj.events if e.kind == "onset"]
    return {
        "first_onset_s": onsets[0].t if onsets else None,
        "first_onset_link": onsets[0].link + 1 if onsets else None,
        "onsets": len(onsets),
        "final_tip_m": [float(v) for v in traj.tip[-1]],
        "files": ["docs/fig1.png", "docs/img/fig1.gif"],
    }


def map_fig4(threads: int | None) -> dict[str, Any]:
    """The Fig. 4a cost landscape with its blocked start angles."""
    import trunkrs
    from trunkrs.planner.api import cost_map
    from trunkrs.planner.plots import plot_cost_map

    path = ROOT / "examples" / "fig4.toml"
    m = cost_map(path, 41, 41, threads=threads)
    sc = trunkrs.load_scenario(path)
    plot_cost_map(m, DOCS / "img" / "map_fig4.png", min_abs_torque=sc.plan["min_abs_torque"])
    torque, angle, dist = m.argmin()
    return {
        "points": int(m.distance.size),
        "blocked": int(m.blocked),
        "failed": int(m.failed),
        "best_torque_nm": torque,
        "best_angle_rad": angle,
        "best_distance_mm": dist * 1e3,
        "files": ["docs/img/map_fig4.png"],
    }


def movable_c(threads: int | None) -> dict[str, Any]:
    """The paper's Fig. 9 case: a placed obstacle steers the tip between two gates."""
    import math

    import numpy as np
    from trunkrs.planner.api import plan_obstacles
    from trunkrs.planner.plots import plot_plan

    path = ROOT / "examples" / "movable_c.toml"
    t0 = time.perf_counter()
    r = plan_obstacles(path, threads=threads)
    wall = time.perf_counter() - t0
    plot_plan(path, r, DOCS / "img" / "movable_c.png")
    obstacles = np.asarray(r.obstacles).reshape(-1, 3)
    roles = r.obstacle_roles or []
    placed = [o for o, role in zip(obstacles, roles, strict=False) if role.get("movable")]
    return {
        "distance_mm": r.distance * 1e3,
        "velocity_deg": math.degrees(r.velocity_angle) if r.velocity_angle is not None else None,
        "placed_x_m": float(placed[0][0]) if placed else None,
        "placed_y_m": float(placed[0][1]) if placed else None,
        "placed_radius_m": float(placed[0][2]) if placed else None,
        "placed_radius_mm": float(placed[0][2]) * 1e3 if placed else None,
        "placed_radius_cm": float(placed[0][2]) * 1e2 if placed else None,
        "tip_x_m": float(r.tip_closest[0]) if r.tip_closest is not None else None,
        "tip_y_m": float(r.tip_closest[1]) if r.tip_closest is not None else None,
        "generations": r.generations,
        "simulations": r.evaluations,
        "stop_reason": r.stop_reason,
        "wall_s": wall,
        "files": ["docs/img/movable_c.png"],
    }


def pickup(threads: int | None) -> dict[str, Any]:
    """The twin pick-up's Fig. 13 comparison and the identified damping."""
    exe = ROOT / ".venv" / "bin" / "trunkrs"
    cli = [str(exe)] if exe.exists() else [sys.executable, "-m", "trunkrs.cli"]
    with tempfile.TemporaryDirectory(prefix="trunkrs-figures-") as tmp:
        run = Path(tmp) / "run1"
        extra = ["--threads", str(threads)] if threads else []
        subprocess.run([*cli, "pickup", "--twin", "--out", str(run), "-q", *extra], check=True)
        subprocess.run(
            [*cli, "identify", str(run), "-q", *extra], check=True, stdout=subprocess.DEVNULL
        )
        shutil.copyfile(run / "fig13.png", DOCS / "pipeline_fig13.png")
        report = (run / "report.md").read_text(encoding="utf-8")
        ident = json.loads((run / "identify.json").read_text(encoding="utf-8"))
    m = re.search(r"closest approach: ([0-9.]+) mm", report)
    damping = ident["parameters"]["damping"]["value"]
    return {
        "closest_approach_mm": float(m.group(1)) if m else None,
        "identified_damping": damping,
        "files": ["docs/pipeline_fig13.png"],
    }


FIGURES = {"fig1": fig1, "map_fig4": map_fig4, "movable_c": movable_c, "pickup": pickup}


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        )
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only", metavar="NAMES", help=f"comma-separated, from {', '.join(FIGURES)}"
    )
    parser.add_argument("--threads", type=int, help="worker threads (default: all cores)")
    parser.add_argument("--check", action="store_true", help="only list stale quoted numbers")
    args = parser.parse_args(argv)
    numbers = json.loads(JSON_PATH.read_text(encoding="utf-8")) if JSON_PATH.exists() else {}
    if args.check:
        stale = stale_markers(numbers)
        print("\n".join(stale) or "every quoted number matches docs/figures.json")
        return 1 if stale else 0
    names = list(FIGURES) if not args.only else args.only.split(",")
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        parser.error(f"unknown figure(s) {unknown}; choose from {', '.join(FIGURES)}")
    for name in names:
        t0 = time.perf_counter()
        print(f"{name} ...", file=sys.stderr, flush=True)
        numbers[name] = FIGURES[name](args.threads)
        numbers[name]["made_at_commit"] = _git_commit()
        print(f"{name}: {time.perf_counter() - t0:.1f} s: {numbers[name]}", file=sys.stderr)
        JSON_PATH.write_text(json.dumps(numbers, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    changed = update_markers(numbers)
    print(
        f"wrote {JSON_PATH.relative_to(ROOT)}; updated numbers in: {', '.join(changed) or 'none'}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
