"""``trunkrs drive`` checks every argument before the serial port is opened: a bad argument
never reaches the drive (the emulator receives nothing, so never ``MO=1``), exits 2 with a
message naming the argument. ``--watchdog 0`` is refused; ``--no-watchdog`` is loud. A failure
of any kind after the motor is on still prints the motor-off line."""

from __future__ import annotations

from pathlib import Path

import pytest
from trunkrs.cli import main
from trunkrs.hardware.emulator import DriveEmulator

BASE = ["--torque", "0.03", "--timeout", "1"]


@pytest.mark.parametrize(
    ("extra", "text"),
    [
        (["--duration", "-1"], "`--duration`: -1.0"),
        (["--duration", "0"], "`--duration`: 0.0"),
        (["--duration", "nan"], "`--duration`: nan"),
        ([], "`--duration`: missing"),
        (["--duration", "0.2", "--rate", "0"], "`--rate`: 0.0"),
        (["--duration", "0.2", "--watchdog", "0"], "to run without the host watchdog"),
        (["--duration", "0.2", "--watchdog", "-1"], "`--watchdog`: -1.0"),
        (["--duration", "0.2", "--timeout", "0"], "`--timeout`: 0.0"),
        (["--duration", "0.2", "--log", "{tmp}/no/such/run.csv"], "does not exist"),
        (["--duration", "0.2", "--log", "{tmp}"], "is a directory"),
        (["--duration", "0.2", "--motor", "{tmp}/missing.toml"], "missing.toml"),
        # settings under which the watchdog can only trip are refused before MO=1
        (["--duration", "0.2", "--rate", "1"], "`--rate 1` with `--watchdog 0.25`"),
        (["--duration", "0.2", "--rate", "4"], "would trip on every cycle"),
        (["--duration", "0.2", "--watchdog", "1e-9"], "`--watchdog`: 1e-09 s (must be >= 0.01"),
        (["--duration", "0.2", "--watchdog", "0.005"], "`--watchdog`: 0.005 s"),
        (["--duration", "0.2", "--rate", "50", "--baud", "300"], "would trip on every cycle"),
        (["--duration", "0.2", "--baud", str(2**40)], "`--baud`: 1099511627776 (must be"),
        (["--duration", "0.2", "--baud", "0"], "`--baud`: 0"),
    ],
)
def test_bad_arguments_never_reach_the_drive(
    emulator: DriveEmulator, tmp_path: Path, capsys: pytest.CaptureFixture[str], extra, text
) -> None:
    argv = ["drive", "--port", emulator.device, *BASE, *[a.format(tmp=tmp_path) for a in extra]]
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert text in err
    assert "Traceback" not in err
    assert emulator.commands() == []  # the port was never opened: no MO=1, nothing at all
    assert not emulator.motor_on


def test_a_bad_profile_never_reaches_the_drive(
    emulator: DriveEmulator, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    profile = tmp_path / "p.toml"
    profile.write_text('[torque]\nkind = "piecewise"\ntimes = [0, 0]\nvalues = [0, 1]\n')
    rc = main(["drive", "--port", emulator.device, "--profile", str(profile)])
    assert rc == 2 and emulator.commands() == []
    assert "p.toml" in capsys.readouterr().err


def test_no_watchdog_is_explicit_and_loud(
    emulator: DriveEmulator, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["drive", "--port", emulator.device, *BASE, "--duration", "0.1", "--no-watchdog"]
    assert main(argv) == 0
    assert "WARNING: --no-watchdog: the host watchdog is OFF" in capsys.readouterr().err
    assert emulator.safe_stop_received()


def test_any_failure_after_motor_on_prints_the_motor_off_line(
    emulator: DriveEmulator, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import trunkrs.hardware

    def broken(*args: object, **kwargs: object) -> None:
        raise ValueError("not a hardware error")

    monkeypatch.setattr(trunkrs.hardware, "run_profile", broken)
    argv = ["drive", "--port", emulator.device, *BASE, "--duration", "0.2", "--watchdog", "3"]
    with pytest.raises(ValueError, match="not a hardware error"):
        main(argv)
    assert "MO=1" in emulator.commands()
    assert "motor off (confirmed by the drive)" in capsys.readouterr().err
    assert emulator.safe_stop_received()
