"""Outputs never destroy a file (issue 19, "Files"), through the real door: both command-line
tools in a child process, real files, FIFOs and symlinks.

Classes: a predictable temporary name that follows a planted symlink; renaming over a device or
a FIFO; an output that is one of the inputs; ``demo-data`` overwriting files; run-folder files
with a private mode, and manifest entries that point outside the run folder."""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from cli_process import build_binary, env, reading_fifo, run, scenario, trunkrs_cmd


def _new_file_mode() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


def _tool(tool: str, *args: object) -> list[str]:
    if tool == "trunkrs":
        return trunkrs_cmd(*map(str, args))
    return [str(build_binary()), *map(str, args)]


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_a_symlink_planted_at_the_temporary_name_is_never_followed(
    tmp_path: Path, tool: str
) -> None:
    """The old temporary names were `.STEM.tmp-PID.SUFFIX` (Python) and `.NAME.tmp-PID`
    (Rust), opened with create+truncate: a symlink planted there truncated its target. The
    child plants them at its own PID just before exec."""
    sc = scenario(tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious\n")
    out = tmp_path / "o.csv"

    def plant() -> None:  # runs in the child, between fork and exec: os.getpid() is its PID
        pid = os.getpid()
        for name in (f".o.tmp-{pid}.csv", f".o.csv.tmp-{pid}"):
            os.symlink(victim, tmp_path / name)

    cmd = _tool(tool, "simulate", sc, "--out", out)
    r = subprocess.run(
        cmd, capture_output=True, text=True, env=env(), timeout=120, preexec_fn=plant
    )
    assert r.returncode == 0, r.stderr
    assert victim.read_text() == "precious\n"
    assert out.read_text().startswith("t,")
    assert stat.S_IMODE(out.stat().st_mode) == _new_file_mode()


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_an_existing_fifo_output_is_written_in_place_not_renamed_over(
    tmp_path: Path, tool: str
) -> None:
    """A device or FIFO named as the output is written directly (`--out /dev/null` used to
    replace the device node with a regular file). A FIFO is used here: the same class, and no
    risk to the machine's /dev/null if it regressed."""
    sc = scenario(tmp_path)
    fifo = tmp_path / "pipe.csv"
    with reading_fifo(fifo) as got:
        r = run(_tool(tool, "simulate", sc, "--out", fifo), timeout=120)
    assert r.returncode == 0, r.stderr
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode), "the FIFO was replaced by a regular file"
    assert got and got[0].startswith(b"t,")


@pytest.mark.parametrize("tool", ["trunkrs", "trunk-plan"])
def test_a_full_disk_is_a_typed_error(tmp_path: Path, tool: str) -> None:
    """A full disk while writing (`/dev/full`, through symlinks in the test's folder, so that a
    regression could only replace the link, never the machine's device) is exit 2 naming the
    file, not a traceback or a panic."""
    sc = scenario(tmp_path)
    full = tmp_path / "full.csv"
    full.symlink_to("/dev/full")
    r = run(_tool(tool, "simulate", sc, "--out", full), timeout=120)
    assert r.returncode == 2, r.stderr
    assert "full.csv" in r.stderr and "No space left" in r.stderr
    assert full.is_symlink()
    assert "Traceback" not in r.stderr and "panicked" not in r.stderr
    if tool == "trunkrs":
        png = tmp_path / "full.png"
        png.symlink_to("/dev/full")
        r = run(trunkrs_cmd("simulate", sc, "--plot", png), timeout=120)
        assert r.returncode == 2, r.stderr
        assert "No space left" in r.stderr and "Traceback" not in r.stderr
        assert png.is_symlink()


def _same_as_input_cases(tmp: Path) -> list[tuple[list[str], Path]]:
    sc = scenario(tmp)
    for name in ("v.avi", "img.png", "trk.csv", "calib.json", "a.png"):
        (tmp / name).write_bytes(b"input bytes\n")
    for name in ("workspace.json", "fig11.json"):  # scenarios named as a study's output file
        (tmp / name).write_bytes(sc.read_bytes())
    link = tmp / "link.toml"
    link.symlink_to(sc)
    profile = tmp / "p.toml"
    profile.write_text("[torque]\nvalue = 0.01\n")
    drive = ["drive", "--port", tmp / "no-port", "--duration", "0.1"]
    return [
        (trunkrs_cmd(*drive, "--profile", profile, "--log", profile), profile),
        (trunkrs_cmd("simulate", sc, "--out", sc), sc),
        (trunkrs_cmd("simulate", sc, "--out", link), sc),  # the same file through a symlink
        (trunkrs_cmd("plan", sc, "--json", sc), sc),
        (trunkrs_cmd("map", sc, "--plot", tmp / "m.png", "--npz", sc), sc),
        (trunkrs_cmd("identify", sc, tmp / "trk.csv", "--json", tmp / "trk.csv"), tmp / "trk.csv"),
        (
            trunkrs_cmd(
                "track", tmp / "v.avi", "--calib", tmp / "calib.json", "--out", tmp / "v.avi"
            ),
            tmp / "v.avi",
        ),  # noqa: E501
        (
            trunkrs_cmd(
                "scene", tmp / "img.png", "--calib", tmp / "calib.json", "--out", tmp / "img.png"
            ),
            tmp / "img.png",
        ),  # noqa: E501
        (
            trunkrs_cmd(
                "calibrate",
                tmp / "a.png",
                "--board",
                "9x6",
                "--square",
                "0.02",
                "--out",
                tmp / "a.png",
            ),
            tmp / "a.png",
        ),  # noqa: E501
        (trunkrs_cmd("validate", sc, "--json", tmp / "v.json", "--mjcf", sc), sc),
        (trunkrs_cmd("workspace", tmp / "workspace.json", "--out", tmp), tmp / "workspace.json"),
        (trunkrs_cmd("robustness", tmp / "fig11.json", "--out", tmp), tmp / "fig11.json"),
        ([str(build_binary()), "simulate", str(sc), "--out", str(sc)], sc),
        ([str(build_binary()), "map", str(sc), "--out", str(link)], sc),
    ]


def test_an_output_that_is_an_input_is_refused_in_every_command(tmp_path: Path) -> None:
    for cmd, victim in _same_as_input_cases(tmp_path):
        before = victim.read_bytes()
        r = run(cmd, timeout=120)
        shown = " ".join(cmd[-6:])
        assert r.returncode == 2, f"{shown}: {r.stderr}"
        assert "same file as the" in r.stderr, f"{shown}: {r.stderr}"
        assert victim.read_bytes() == before, f"{shown} changed its input"


def test_demo_data_refuses_to_overwrite_existing_files(tmp_path: Path) -> None:
    mine = tmp_path / "snapshot.png"
    mine.write_bytes(b"my own picture")
    r = run(trunkrs_cmd("demo-data", tmp_path, "--frames", "2"), timeout=120)
    assert r.returncode == 2, r.stderr
    assert "snapshot.png" in r.stderr and "--force" in r.stderr
    assert mine.read_bytes() == b"my own picture"
    assert not (tmp_path / "tip.avi").exists()


def test_run_folder_files_get_the_mode_of_other_outputs(tmp_path: Path) -> None:
    code = (
        "import sys; from trunkrs.pipeline.rundir import RunFolder; "
        "RunFolder.create(sys.argv[1], {'a': 1}, resume=False)"
    )
    r = run([sys.executable, "-c", code, tmp_path / "run"])
    assert r.returncode == 0, r.stderr
    manifest = tmp_path / "run" / "run.json"
    assert stat.S_IMODE(manifest.stat().st_mode) == _new_file_mode()


@pytest.mark.parametrize("entry", ["../x.toml", "/dev/zero", "sub/../../x.toml"])
def test_a_run_manifest_entry_outside_the_run_folder_is_refused(tmp_path: Path, entry: str) -> None:
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    outside = scenario(tmp_path, "x.toml")
    for name in ("plan.json", "track.csv", "drive.csv"):
        (run_dir / name).write_text("{}\n")
    steps = {
        "plan": {"done": True, "artefacts": ["plan.json"], "scenario": entry},
        "execute": {"done": True, "artefacts": ["drive.csv"]},
        "track": {"done": True, "artefacts": ["track.csv"]},
    }
    (run_dir / "run.json").write_text(
        json.dumps({"format": "trunkrs-run-1", "settings": {}, "steps": steps})
    )
    r = run(trunkrs_cmd("identify", run_dir), timeout=60)
    assert r.returncode == 2, r.stderr
    assert "not a path inside the run folder" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
    assert outside.exists()
