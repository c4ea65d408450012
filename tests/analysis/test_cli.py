"""The analysis commands write their tables and figures; bad input exits with code 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
import trunkrs
from trunkrs.cli import main


def _scene(tmp_path: Path, sc: trunkrs.Scenario) -> str:
    p = tmp_path / "scene.toml"
    p.write_text(sc.to_toml())
    return str(p)


def test_robustness_writes_table1_and_figures(tmp_path: Path, fig2_short) -> None:  # noqa: ANN001
    out = tmp_path / "rob"
    code = main(
        [
            "robustness",
            _scene(tmp_path, fig2_short),
            "--noise",
            "10,50",
            "--runs",
            "3",
            "--free-runs",
            "2",
            "--out",
            str(out),
            "-q",
        ]
    )
    assert code == 0
    rows = list(csv.DictReader((out / "table1.csv").open()))
    assert [r["noise_pct"] for r in rows] == ["10.0", "50.0"]
    assert all(r["runs"] == "3" for r in rows)
    for name in ("fig2a", "fig2b", "fig2c", "fig11a", "fig11b"):
        assert (out / f"{name}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "| ±10 % |" in (out / "table1.md").read_text()
    code = main(
        [
            "robustness",
            _scene(tmp_path, fig2_short),
            "--obstacle-noise",
            "1",
            "--runs",
            "3",
            "--out",
            str(out),
            "-q",
        ]
    )
    assert code == 0
    assert (out / "fig3a.png").exists() and (out / "fig3b.png").exists()
    assert (out / "obstacle_noise.csv").read_text().startswith("obstacle_noise_pct,quantity,along")
    assert (out / "obstacle_noise.csv").read_text().splitlines()[1].split(",")[1:3] == ["r", "arc"]
    args = ["robustness", _scene(tmp_path, fig2_short), "--noise", "10", "--runs", "2"]
    assert main([*args, "--free-runs", "0", "--along", "time", "--out", str(out), "-q"]) == 0
    assert "S along the normalised time t/T" in (out / "table1.md").read_text()
    md = (out / "table1.md").read_text()
    assert "SD of the tip's distance r from the base" in md
    assert main([*args, "--free-runs", "0", "--quantity", "position", "--out", str(out), "-q"]) == 0
    assert "SD of the tip position across the runs" in (out / "table1.md").read_text()


def test_workspace_writes_json_and_png(tmp_path: Path, fig2_short) -> None:  # noqa: ANN001
    code = main(
        [
            "workspace",
            _scene(tmp_path, fig2_short),
            "--samples",
            "4",
            "--cells",
            "40",
            "--out",
            str(tmp_path / "ws"),
            "-q",
        ]
    )
    assert code == 0
    doc = json.loads((tmp_path / "ws" / "workspace.json").read_text())
    assert {"flexible_area_m2", "rigid_area_m2", "flexible_only_area_m2"} <= doc.keys()
    assert (tmp_path / "ws" / "workspace.png").stat().st_size > 1000


def test_bad_input_exits_2(tmp_path: Path, fig2_short, capsys) -> None:  # noqa: ANN001
    scene = _scene(tmp_path, fig2_short)
    assert (
        main(
            [
                "robustness",
                scene,
                "--noise",
                "120",
                "--runs",
                "3",
                "--out",
                str(tmp_path / "x"),
                "-q",
            ]
        )
        == 2
    )
    assert "noise" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["workspace", scene, "--samples", "2", "--out", str(blocker / "sub")]) == 2
    assert "not writable" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:
        main(["robustness", scene, "--noise", "ten", "--out", str(tmp_path / "y")])
    assert e.value.code == 2
    # --along and --quantity run the API's own validators: the same message as from Python.
    from trunkrs.analysis import AnalysisError
    from trunkrs.analysis.parametrise import check_along, check_quantity

    for flag, bad, check in (
        ("--along", "distance", check_along),
        ("--quantity", "x", check_quantity),
    ):
        with pytest.raises(AnalysisError) as api:
            check(bad)
        with pytest.raises(SystemExit) as e:
            main(["robustness", scene, flag, bad, "--out", str(tmp_path / "y")])
        assert e.value.code == 2
        assert str(api.value) in capsys.readouterr().err


def test_validate_writes_json_and_plot(tmp_path: Path, free_short) -> None:  # noqa: ANN001
    pytest.importorskip("mujoco", reason="MuJoCo is not installed")
    out = tmp_path / "val.json"
    sc = free_short.replace(duration=0.03)
    assert main(["validate", _scene(tmp_path, sc), "--json", str(out), "--tol", "1e-4"]) == 0
    doc = json.loads(out.read_text())
    assert doc["max_tip_deviation_m"] < 1e-4
    assert out.with_suffix(".png").exists()
