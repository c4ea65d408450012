"""Bad settings of ``pickup``, ``emulate-drive`` and ``report`` through the real command line (a
child process): a typed error naming the setting, exit 2, no traceback, nothing stored; and a
drive that goes dead during a twin pick-up: the run says so, records it in run.json, exits 4."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from cli_process import TRUNKRS, env
from trunkrs.pipeline.pickup import Pickup, PickupOptions
from trunkrs.pipeline.rundir import MANIFEST, RunFolder


def _trunkrs(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*TRUNKRS, *args], env=env(), capture_output=True, text=True, timeout=timeout
    )


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--rate", "0"], "`--rate`: 0.0"),
        (["--rate", "nan"], "`--rate`: nan"),
        (["--rate", "0.5"], "would trip on every cycle"),
        (["--twin-fault", "bogus"], "invalid twin fault 'bogus'"),
        (["--population", "1"], "`--population`: 1"),
        (["--population", "100000"], "exceeds the planner's cap"),
        (["--generations", "0"], "`--generations`: 0"),
        (["--seed", str(2**70)], "`--seed`"),
        (["--baud", str(2**40)], "`--baud`: 1099511627776"),
        (["--twin-damping", "nan"], "damping_nm_s_per_rad"),
        (["--fps", "1e7"], "`--fps`: 10000000.0 (exceeds the cap of 10000"),
        (["--twin-fault-after", "-1"], "argument --twin-fault-after: -1 is out of range"),
    ],
)
def test_pickup_refuses_bad_settings_before_any_work(tmp_path: Path, args, text) -> None:
    out = tmp_path / "run"
    res = _trunkrs("pickup", "--twin", "--out", str(out), "-q", *args, timeout=60)
    assert res.returncode == 2, res.stderr
    assert text in res.stderr and "Traceback" not in res.stderr
    assert not (out / MANIFEST).exists()  # nothing stored: a corrected rerun is not refused


@pytest.mark.parametrize(
    ("args", "text"),
    [
        (["--inertia", "0"], "`--inertia`: 0.0"),
        (["--damping", "nan"], "`--damping`: nan"),
        (["--latency", "nan"], "`--latency`: nan"),
        (["--latency", "-1"], "`--latency`: -1.0"),
        (["--max-current", "nan"], "`--max-current`: nan"),
        (["--duration", "nan"], "`--duration`: nan"),
        (["--line-baud", str(2**40)], "`--line-baud`"),
    ],
)
def test_emulate_drive_refuses_bad_numbers(args, text) -> None:
    res = _trunkrs("emulate-drive", *args, timeout=60)
    assert res.returncode == 2, res.stderr
    assert text in res.stderr and "Traceback" not in res.stderr
    assert res.stdout == ""  # no device was opened


@pytest.mark.parametrize(
    "manifest",
    [
        b"{",
        b"\xff\xfe",
        b"[]",
        b'{"format": "trunkrs-run-1", "steps": []}',
        b'{"format": "trunkrs-run-1", "steps": {"plan": 5}}',
        b'{"format": "trunkrs-run-1", "steps": {"plan": {"done": true, "artefacts": [1]}}}',
        b'{"format": "trunkrs-run-1", "steps": {"plan": {"done": true, "seconds": "x"}}}',
    ],
)
def test_report_on_a_malformed_run_json(tmp_path: Path, manifest: bytes) -> None:
    (tmp_path / MANIFEST).write_bytes(manifest)
    res = _trunkrs("report", str(tmp_path), timeout=60)
    assert res.returncode == 2, res.stderr
    assert "run.json" in res.stderr and "Traceback" not in res.stderr


@pytest.mark.parametrize(
    ("settings", "text"),
    [
        ({}, "setting 'mode' is None"),
        ({"mode": 5}, "setting 'mode' is 5"),
        ({"mode": "twin", "population": "x", "twin": {}}, "setting 'population' is 'x'"),
        ({"mode": "twin", "population": 1, "twin": {}}, "stored invalid value for `--population`"),
        ({"mode": "twin", "rate_hz": -1, "twin": {}}, "stored invalid value for `--rate`: -1"),
        ({"mode": "twin", "twin": {"fps": "x"}}, "setting 'twin' is invalid"),
        ({"mode": "twin", "twin": 3}, "setting 'twin' is 3"),
        ({"mode": "hardware", "port": 3}, "setting 'port' is 3"),
        ({"mode": "twin", "motor": 7, "twin": {}}, "setting 'motor' is 7"),
    ],
)
def test_resume_of_a_damaged_manifest_is_a_typed_error(tmp_path: Path, settings, text) -> None:
    """The settings a resumed run reads back are checked as the command line's are: an edited
    or damaged run.json used to end in a KeyError or TypeError traceback."""
    manifest = {"format": "trunkrs-run-1", "settings": settings, "steps": {}}
    (tmp_path / MANIFEST).write_text(json.dumps(manifest))
    res = _trunkrs("pickup", "--twin", "--out", str(tmp_path), "--resume", "-q", timeout=60)
    assert res.returncode == 2, res.stderr
    assert text in res.stderr and "run.json" in res.stderr, res.stderr
    assert "Traceback" not in res.stderr


def test_resume_replaces_a_bad_stored_population(tmp_path: Path) -> None:
    """`--resume --population 12` over a stored 1 (written by an older version) is accepted."""
    manifest = {"format": "trunkrs-run-1", "settings": {"mode": "twin", "population": 1,
                                                        "twin": {}}, "steps": {}}  # fmt: skip
    (tmp_path / MANIFEST).write_text(json.dumps(manifest))
    pick = Pickup(PickupOptions(out=tmp_path, resume=True, population=12, quiet=True))
    assert pick.run_folder.settings["population"] == 12
    assert RunFolder.open(tmp_path).settings["population"] == 12


def test_resume_with_a_new_population_replaces_the_stored_one(twin_run_copy: Path) -> None:
    before = RunFolder.open(twin_run_copy)
    assert before.is_complete("plan")
    pick = Pickup(PickupOptions(out=twin_run_copy, resume=True, population=13, quiet=True))
    assert pick.run_folder.settings["population"] == 13
    stored = RunFolder.open(twin_run_copy)
    assert stored.settings["population"] == 13
    assert stored.is_complete("scene") and not stored.is_complete("plan")
    assert not stored.is_complete("execute")


def test_a_dead_drive_during_a_pickup_is_said_and_recorded(tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = _trunkrs(
        "pickup", "--twin", "--out", str(out), "-q", "--twin-fault", "hang",
        "--twin-fault-after", "20", timeout=300,
    )  # fmt: skip
    assert res.returncode == 4, res.stderr
    assert "the drive went dead (it stopped answering)" in res.stderr
    assert "motor off NOT confirmed" in res.stderr and "Traceback" not in res.stderr
    info = json.loads((out / MANIFEST).read_text())["steps"]["execute"]
    assert not info["done"] and info["failure"] == "dead"
    assert info["stop"]["motor_off_confirmed"] is False and info["stop"]["raw_stop_written"]
    assert info["cycles_logged"] >= 19
