"""Torque profiles, the crash-safe drive log and its replay as a piecewise-linear profile."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import tomllib
from trunkrs.hardware import (
    ConstantTorque,
    DriveLogWriter,
    PiecewiseLinearTorque,
    ProfileError,
    Sample,
    load_profile,
    profile_from_log,
    read_drive_log,
)
from trunkrs.hardware.log import COLUMNS
from trunkrs.hardware.replay import main as replay_main
from trunkrs.hardware.replay import torque_table_from_log


def test_piecewise_interpolates_and_holds_ends() -> None:
    p = PiecewiseLinearTorque([0.0, 0.1, 0.3], [0.0, 0.02, -0.02])
    assert p(0.05) == pytest.approx(0.01)
    assert p(0.2) == pytest.approx(0.0)
    assert p(-1.0) == 0.0 and p(5.0) == -0.02


@pytest.mark.parametrize(
    ("times", "values"),
    [([0.0, 0.0], [1.0, 2.0]), ([0.0, 1.0], [1.0]), ([], []), ([0.0, float("nan")], [0, 0])],
)
def test_bad_piecewise_profiles(times: list[float], values: list[float]) -> None:
    with pytest.raises(ProfileError):
        PiecewiseLinearTorque(times, values)


def test_load_profile_from_scenario_style_toml(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    path.write_text(
        '[chain]\nlinks = 10\n[torque]\nkind = "piecewise"\ntimes = [0, 0.2]\nvalues = [0, 0.05]\n'
    )
    p = load_profile(path)
    assert isinstance(p, PiecewiseLinearTorque) and p(0.1) == pytest.approx(0.025)
    path.write_text('[torque]\nkind = "constant"\nvalue = 0.085\n')
    assert load_profile(path)(0.3) == 0.085
    for bad in ('kind = "sine"', 'kind = "constant"\nvalue = "x"', 'kind = "piecewise"'):
        path.write_text(f"[torque]\n{bad}\n")
        with pytest.raises(ProfileError):
            load_profile(path)
    path.write_text("[chain]\n")
    with pytest.raises(ProfileError, match="no \\[torque\\]"):
        load_profile(path)


def test_profiles_round_trip_through_toml() -> None:
    p = PiecewiseLinearTorque([0.0, 0.1], [0.01, 0.03])
    table = tomllib.loads(p.to_toml())["torque"]
    assert table == {"kind": "piecewise", "times": [0.0, 0.1], "values": [0.01, 0.03]}
    assert tomllib.loads(ConstantTorque(0.085).to_toml())["torque"]["value"] == 0.085


def _sample(t: float, torque: float) -> Sample:
    return Sample(t, torque, torque * 10, torque * 9, 5, -3, torque, torque * 0.9, 0.1, -0.2)


def test_log_round_trip_and_replay(tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    with DriveLogWriter(path) as log:
        for k in range(5):
            log.write(_sample(0.01 * k, 0.02 * k))
    data = read_drive_log(path)
    assert tuple(data) == COLUMNS
    assert np.allclose(data["t_s"], [0, 0.01, 0.02, 0.03, 0.04])
    times, torques = profile_from_log(path)
    assert np.allclose(torques, 0.9 * 0.02 * np.arange(5))
    _, commanded = profile_from_log(path, source="commanded")
    assert np.allclose(commanded, 0.02 * np.arange(5))
    # the replay table parses as a scenario [torque] table and reproduces the profile
    table = tomllib.loads(torque_table_from_log(str(path)))["torque"]
    assert table["kind"] == "piecewise"
    replay = PiecewiseLinearTorque(table["times"], table["values"])
    assert replay(0.015) == pytest.approx(0.9 * 0.03)
    # a log is itself a valid --profile
    assert load_profile(path)(0.015) == pytest.approx(0.9 * 0.03)


def test_rows_are_on_disk_before_close_and_torn_lines_are_skipped(tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    log = DriveLogWriter(path)
    log.write(_sample(0.0, 0.01))
    log.write(_sample(0.01, 0.02))
    # not closed: the rows must already be readable (flushed as they go) in the temporary
    # file next to the log, which is where they are after SIGKILL or a power cut
    assert log.temp_path is not None and log.temp_path.parent == tmp_path
    assert not path.exists()
    assert len(read_drive_log(log.temp_path)["t_s"]) == 2
    log.close()
    assert log.temp_path is None and len(read_drive_log(path)["t_s"]) == 2
    with open(path, "a") as f:
        f.write("0.02,0.03,0.3")  # a torn last line, as after a crash mid-write
    assert len(read_drive_log(path)["t_s"]) == 2


def test_replay_drops_non_increasing_times(tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    with DriveLogWriter(path) as log:
        for t in (0.0, 0.01, 0.01, 0.005, 0.02):
            log.write(_sample(t, 0.01))
    times, _ = profile_from_log(path)
    assert np.all(np.diff(times) > 0) and len(times) == 3


def test_bad_logs(tmp_path: Path) -> None:
    path = tmp_path / "x.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(ProfileError, match="not a trunkrs drive log"):
        read_drive_log(path)
    path.write_text(",".join(COLUMNS) + "\n")
    with pytest.raises(ProfileError, match="no samples"):
        profile_from_log(path)
    with pytest.raises(ProfileError, match="source"):
        profile_from_log(path, source="guess")


def test_replay_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "run.csv"
    with DriveLogWriter(path) as log:
        log.write(_sample(0.0, 0.01))
        log.write(_sample(0.1, 0.02))
    assert replay_main([str(path)]) == 0
    assert tomllib.loads(capsys.readouterr().out)["torque"]["times"] == [0.0, 0.1]
    assert replay_main([str(tmp_path / "missing.csv")]) == 2
