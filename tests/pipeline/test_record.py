"""The run records what the drive really did, the twin is reproducible, and identification fits
to the record: a stalled cycle is recorded and warned about, two twin pick-ups with the same
settings give the same record, and ``identify`` on the stalled run recovers the twin's damping
within 2 %. A record without the drive's acknowledgement times (an older log) is flagged."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from trunkrs.cli import main
from trunkrs.hardware import read_drive_log
from trunkrs.pipeline.pickup import PickupOptions, run_pickup
from trunkrs.pipeline.rundir import RunFolder
from trunkrs.pipeline.twin import TwinConfig

pytest.importorskip("scipy")

TWIN_DAMPING = TwinConfig().damping_nm_s_per_rad


def _execute(run: Path) -> dict:
    info = RunFolder.open(run).step_info("execute")
    info.pop("seconds")
    return info


def test_a_stalled_cycle_is_recorded_and_warned(stall_run: Path) -> None:
    info = _execute(stall_run)
    assert info["done"] and info["motor_off_confirmed"]
    # the host's record and the drive's own view of the on-time agree
    assert info["on_time_s"] == pytest.approx(info["twin_drive"]["on_time_s"], abs=2e-3)
    assert 0.65 < info["on_time_s"] < 0.72  # 0.5 s planned + the 0.2 s stall
    assert info["max_tc_gap_s"] > 0.19 and info["overruns"] >= 1
    text = " ".join(info["warnings"])
    assert "stalled for" in text and "instead of 0.500 s" in text
    log = read_drive_log(stall_run / "drive.csv")
    assert np.all(np.isfinite(log["tc_acked_s"])) and np.all(log["tc_acked_s"] >= log["t_s"])
    assert (stall_run / "executed.toml").is_file()


def test_two_twin_pickups_give_the_same_record(stall_run: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    cfg = TwinConfig.from_dict(RunFolder.open(stall_run).settings["twin"])
    run_pickup(PickupOptions(out=again, twin=True, quiet=True, twin_config=cfg))
    for name in ("drive.csv", "executed.toml", "track.csv", "twin_truth.npz"):
        assert (again / name).read_bytes() == (stall_run / name).read_bytes(), name
    assert _execute(again) == _execute(stall_run)


def test_identify_on_the_stalled_run_fits_within_2_percent(
    stall_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "fit.json"
    assert main(["identify", str(stall_run), "--json", str(out), "-q", "--threads", "2"]) == 0
    printed = capsys.readouterr().out
    res = json.loads(out.read_text())
    b = res["parameters"]["damping"]
    assert abs(b["value"] - TWIN_DAMPING) / TWIN_DAMPING < 0.02
    assert abs(b["value"] - TWIN_DAMPING) < 5 * b["sigma"]  # σ is not an order too small
    assert b["sigma"] >= res["sigma_independent"]["damping"]
    assert any("stalled" in w for w in res["warnings"]) and "warning: drive timing" in printed
    assert res["rms_residual_m"]["fitted"] < 1e-3


def test_a_record_without_acknowledgement_times_is_flagged(stall_run: Path, tmp_path: Path) -> None:
    """The old log format (cycle starts and measured current only) misplaces the end of a
    stalled torque: the fit is off and says why."""
    run = tmp_path / "old"
    shutil.copytree(stall_run, run)
    rows = list(csv.reader((run / "drive.csv").open()))
    with (run / "drive.csv").open("w", newline="") as fh:
        csv.writer(fh, lineterminator="\n").writerows(r[:10] for r in rows)
    assert main(["identify", str(run), "-q", "--threads", "2"]) == 0
    res = json.loads((run / "identify.json").read_text())
    text = " ".join(res["warnings"])
    assert "no TC acknowledgement times" in text
    off = abs(res["parameters"]["damping"]["value"] - TWIN_DAMPING) / TWIN_DAMPING
    assert off < 0.02 or "the model misses part of the motion" in text


def test_the_run_folder_scene_is_flagged_as_a_trap(
    twin_run: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """RUN/scenario.toml keeps the template's torque: fitting damping and mass to it scales both
    by the torque ratio. The executed scenario is in RUN/executed.toml and gives the truth."""
    out = tmp_path / "trap.json"
    argv = ["identify", str(twin_run / "scenario.toml"), str(twin_run / "track.csv")]
    argv += ["--params", "damping,mass", "--json", str(out), "-q", "--threads", "2"]
    assert main(argv) == 0
    res = json.loads(out.read_text())
    text = " ".join(res["warnings"])
    assert "executed.toml" in text and "a torque" in text
    assert "correlation damping–mass" in capsys.readouterr().out
    out2 = tmp_path / "executed.json"
    argv = ["identify", str(twin_run / "executed.toml"), str(twin_run / "track.csv")]
    argv += ["--params", "damping,mass", "--json", str(out2), "-q", "--threads", "2"]
    assert main(argv) == 0
    res2 = json.loads(out2.read_text())
    b = res2["parameters"]["damping"]["value"]
    assert abs(b - TWIN_DAMPING) / TWIN_DAMPING < 0.02
    assert res2["parameters"]["mass"]["value"] == pytest.approx(0.03, rel=0.02)
    assert not res2["warnings"]


def test_the_twin_seed_is_asked_for_on_the_command_line(twin_run: Path, tmp_path: Path) -> None:
    """``--twin-seed N``: two pick-ups with the same seed give the same record; another seed
    (the default 1 of ``twin_run``) another camera noise, so another track."""
    runs = [tmp_path / "a", tmp_path / "b"]
    for run in runs:
        argv = ["pickup", "--twin", "--out", str(run), "--twin-seed", "7", "-q", "--threads", "2"]
        assert main(argv) == 0
    for name in ("drive.csv", "executed.toml", "track.csv", "twin_truth.npz"):
        assert (runs[0] / name).read_bytes() == (runs[1] / name).read_bytes(), name
    assert RunFolder.open(runs[0]).settings["twin"]["seed"] == 7
    assert RunFolder.open(twin_run).settings["twin"]["seed"] == 1
    assert (runs[0] / "track.csv").read_bytes() != (twin_run / "track.csv").read_bytes()
    with pytest.raises(SystemExit):
        main(["pickup", "--twin", "--out", str(tmp_path / "c"), "--twin-seed", "-1", "-q"])
