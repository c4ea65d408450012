"""The motor goes off on every signal and every lost line, through the real door: ``trunkrs
drive`` in a child process against the pty drive emulator, real signals, a real lost line.

- every catchable ending signal (SIGQUIT, SIGALRM, SIGUSR1, ...): TC=0 and MO=0 reach the drive
  before the process ends, exit 130;
- SIGTSTP (Ctrl-Z): the motor is off before the process stops; after SIGCONT the run ends and
  the motor stays off;
- SIGSTOP (cannot be caught) and SIGKILL: the drive guardian process stops the motor;
- a lost line (the emulator process dies): the stop is tried, a warning says it is not
  confirmed, exit 4, no traceback; ``termios.error`` from the port is handled like any other."""

from __future__ import annotations

import signal
import subprocess
import termios
import time
from pathlib import Path

import pytest
from cli_process import TRUNKRS
from trunkrs.hardware import DriveSession, ElmoDrive, SessionTerminated, load_motor
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.hardware.signals import ENDING_SIGNALS, signal_name

from hardware.child_process import (
    SLOW_OK_SESSION,
    drive_cli,
    emulated_drive,
    finish,
    process_state,
)


def _torques_with_motor_on(emu: DriveEmulator) -> int:
    with emu._cond:
        return sum(1 for r in emu.received if r.text.startswith("TC=") and r.motor_on_before)


def _after_last_motor_on(emu: DriveEmulator) -> list[str]:
    texts = emu.commands()
    last_on = max((i for i, t in enumerate(texts) if t == "MO=1"), default=-1)
    return texts[last_on + 1 :]


def _wait_running(emu: DriveEmulator, child: subprocess.Popen[str]) -> None:
    ok = emu.wait_for(lambda e: _torques_with_motor_on(e) >= 10, timeout_s=60)
    if not ok:
        child.kill()
        raise AssertionError(f"the drive never ran: {child.communicate()}")


@pytest.mark.parametrize(
    "sig",
    [signal.SIGQUIT, signal.SIGALRM, signal.SIGUSR1, signal.SIGUSR2, signal.SIGPIPE],
    ids=lambda s: signal.Signals(s).name,
)
def test_cli_ending_signal_stops_the_motor_first(emulator: DriveEmulator, sig: int) -> None:
    child = drive_cli(emulator.device, "--duration", "60", "--watchdog", "3")
    _wait_running(emulator, child)
    child.send_signal(sig)
    _, err = finish(child)
    assert child.returncode == 130, err
    assert signal.Signals(sig).name in err and "motor off (confirmed by the drive)" in err
    assert "Traceback" not in err
    assert emulator.safe_stop_received()


def test_every_ending_signal_is_caught_in_a_session(emulator: DriveEmulator) -> None:
    """In-process, each signal the session promises to catch (real-time ones included) raises
    SessionTerminated with the motor switched off."""
    drive = ElmoDrive.open(emulator.device)
    named = [s for s in ENDING_SIGNALS if not signal_name(s).startswith("SIGRTMIN+")]
    sigs = [s for s in named if signal.getsignal(s) is signal.SIG_DFL]
    sigs += [signal.SIGPIPE, signal.SIGRTMIN, signal.SIGRTMAX]  # SIGPIPE: Python ignores it
    assert signal.SIGQUIT in sigs and signal.SIGRTMIN in sigs and signal.SIGRTMAX in sigs
    try:
        for sig in dict.fromkeys(sigs):
            with pytest.raises(SessionTerminated, match=signal_name(sig).replace("+", r"\+")):
                with DriveSession(drive, load_motor(), SLOW_OK_SESSION) as session:
                    session.step(0.03, 0.0)
                    signal.raise_signal(sig)
                    session.step(0.03, 0.0)  # pragma: no cover - the signal raised already
            assert emulator.safe_stop_received(), signal_name(sig)
            assert signal.getsignal(sig) in (signal.SIG_DFL, signal.SIG_IGN)
    finally:
        drive.close()


def test_ctrl_z_stops_the_motor_before_the_process_stops_and_never_resumes(
    emulator: DriveEmulator,
) -> None:
    child = drive_cli(emulator.device, "--duration", "60", "--watchdog", "3")
    _wait_running(emulator, child)
    child.send_signal(signal.SIGTSTP)
    deadline = time.monotonic() + 30
    while process_state(child.pid) != "T":
        assert time.monotonic() < deadline, "the process never stopped"
        time.sleep(0.05)
    assert emulator.safe_stop_received()  # off before the process stopped
    sent = len(emulator.commands())
    time.sleep(0.5)
    assert len(emulator.commands()) == sent  # a stopped process sends nothing
    child.send_signal(signal.SIGCONT)
    _, err = finish(child)
    assert child.returncode == 130, err
    assert "SIGTSTP" in err and "not resumed" in err and "Traceback" not in err
    assert emulator.commands().count("MO=1") == 1  # never switched on again
    tail = _after_tc0(_after_last_motor_on(emulator))
    assert not any(t.startswith("TC=") and float(t[3:]) != 0 for t in tail)  # no torque again
    assert not emulator.motor_on


def _after_tc0(tail: list[str]) -> list[str]:
    first = next(i for i, t in enumerate(tail) if t.startswith("TC=") and float(t[3:]) == 0)
    return tail[first:]


def test_sigstop_the_guardian_stops_the_motor_and_sigcont_does_not_resume(
    emulator: DriveEmulator,
) -> None:
    child = drive_cli(emulator.device, "--duration", "60", "--watchdog", "0.5")
    _wait_running(emulator, child)
    child.send_signal(signal.SIGSTOP)  # uncatchable: every thread of the host freezes
    try:
        assert emulator.wait_for(lambda e: not e.motor_on, timeout_s=20)
        assert emulator.safe_stop_received()
    finally:
        child.send_signal(signal.SIGCONT)
    _, err = finish(child)
    assert child.returncode in (4, 130), err
    assert "no sign of life from the host" in err  # the guardian says what it did
    assert "not resumed" in err or "watchdog" in err
    assert "Traceback" not in err
    assert not emulator.motor_on
    assert emulator.commands().count("MO=1") == 1


def test_sigkill_the_guardian_stops_the_motor(emulator: DriveEmulator) -> None:
    child = drive_cli(emulator.device, "--duration", "60", "--watchdog", "3")
    _wait_running(emulator, child)
    child.kill()
    _, err = finish(child)
    assert emulator.wait_for(lambda e: not e.motor_on, timeout_s=20)
    assert emulator.safe_stop_received()
    assert "the host process ended with the motor on" in err


def test_lost_line_tries_the_stop_warns_and_exits_4(tmp_path: Path) -> None:
    with emulated_drive([*TRUNKRS, "emulate-drive"]) as (emu, device):
        log = tmp_path / "run.csv"
        child = drive_cli(device, "--duration", "60", "--watchdog", "3", "--log", str(log))
        deadline = time.monotonic() + 60

        def rows() -> int:  # during the run the rows are in the log's temporary file
            return sum(p.read_text().count("\n") for p in tmp_path.glob(".run.*.tmp.csv"))

        while rows() <= 10:  # the motor is on
            assert child.poll() is None and time.monotonic() < deadline, child.communicate()
            time.sleep(0.05)
        emu.kill()  # the line is gone: the pty's master closes
        _, err = finish(child)
    assert child.returncode == 4, err
    assert "WARNING: motor off NOT confirmed" in err and "Traceback" not in err
    assert "switch the drive's power off" in err
    assert log.read_text().count("\n") > 10, "the rows of the lost run were not kept at --log"
    assert not list(tmp_path.glob(".run.*")), "the temporary file was left behind"


def test_termios_error_from_the_port_still_writes_the_raw_stop(
    emulator: DriveEmulator, monkeypatch: pytest.MonkeyPatch
) -> None:
    drive = ElmoDrive.open(emulator.device)
    session = DriveSession(drive, load_motor(), SLOW_OK_SESSION)
    try:
        with pytest.raises(Exception) as info:  # noqa: PT011 - the type is checked below
            with session:
                session.step(0.03, 0.0)

                def broken() -> None:
                    raise termios.error(5, "Input/output error")

                monkeypatch.setattr(drive._port, "reset_input_buffer", broken)
                session.step(0.03, 0.0)
    finally:
        monkeypatch.undo()
        drive.close()
    assert type(info.value).__name__ == "DriveConnectionError"
    report = session.stop_report
    assert report is not None and not report.motor_off_confirmed
    assert report.raw_stop_written is True
    assert emulator.wait_for(lambda e: not e.motor_on, timeout_s=10)
    assert emulator.safe_stop_received()
