"""DriveSession and run_profile through a real pseudo-terminal: the start and stop sequences, every
fault path, signals, the watchdog, and the log surviving an error. Each fault test checks what the
emulated drive RECEIVED: zero torque, then motor off."""

from __future__ import annotations

import signal
import time
from pathlib import Path

import pytest
from trunkrs.hardware import (
    ConstantTorque,
    DriveConfig,
    DriveError,
    DriveFault,
    DriveSession,
    DriveTimeout,
    MotorConfigError,
    SessionConfig,
    SessionTerminated,
    WatchdogTimeout,
    read_drive_log,
    run_profile,
)
from trunkrs.hardware.emulator import DriveEmulator

from hardware.child_process import SLOW_OK_SESSION

FAST_FAIL_DRIVE = DriveConfig(command_timeout_s=0.05, retries=1)
FAST_FAIL_SESSION = SessionConfig(watchdog_s=0.3, motor_on_timeout_s=0.3, stop_timeout_s=0.05)


def _index(commands: list[str], text: str, start: int = 0) -> int:
    return commands.index(text, start)


def test_full_session(emulator: DriveEmulator, open_drive, motor, tmp_path: Path) -> None:
    drive = open_drive(emulator)
    log = tmp_path / "run.csv"
    with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
        assert emulator.motor_on and emulator.model.um == 1
        summary = run_profile(session, ConstantTorque(0.03), 0.2, rate_hz=200, log_path=log)
    report = session.stop_report
    assert report is not None and report.motor_off_confirmed and report.torque_zeroed
    assert not session.active and not emulator.motor_on
    cmds = emulator.commands()
    # start sequence, in order
    order = ["MO=0", "HX=0", "SR", "MF", "UM=1", "MC", "PL[2]=1.00000", "PL[1]=1.00000"]
    order += ["CL[1]=0.50000", "TC=0.00000", "MO=1"]
    positions = [_index(cmds, c) for c in order]
    assert positions == sorted(positions)
    # limits read back, motor on confirmed
    assert cmds[_index(cmds, "PL[1]=1.00000") + 1] == "PL[1]"
    assert cmds[_index(cmds, "MO=1") + 1] == "MO"
    # stop sequence at the end
    assert cmds[-3:] == ["TC=0", "MO=0", "MO"]
    assert emulator.safe_stop_received()
    # the motor was driven with the mapped current, never beyond the host limit
    expected = float(f"{motor.current_for_torque_a(0.03):.5f}"[:7])
    assert expected in emulator.torque_commands_a()
    assert max(abs(c) for c in emulator.torque_commands_a()) <= motor.current_limit_a
    rows = read_drive_log(log)
    assert len(rows["t_s"]) == summary.samples + 1  # + the final zero-torque row
    assert rows["torque_request_nm"][-1] == 0.0 and rows["current_command_a"][-1] == 0.0
    assert summary.samples > 0 and summary.max_abs_current_command_a == pytest.approx(expected)
    assert rows["position_counts"][-2] > 0  # the emulated plant turned


def test_start_refuses_a_latched_fault(emulator: DriveEmulator, open_drive, motor) -> None:
    drive = open_drive(emulator)
    emulator.model.mf = 0x8  # a peak-current fault left over from an earlier run
    with pytest.raises(DriveFault, match="before start") as info:
        DriveSession(drive, motor, SLOW_OK_SESSION).start()
    assert "peak_current_exceeded" in str(info.value)
    assert "MO=1" not in emulator.commands() and not emulator.motor_on
    # acknowledged, the session starts and MO=1 clears MF
    with DriveSession(drive, motor, SessionConfig(acknowledge_faults=True, watchdog_s=3.0)):
        assert emulator.motor_on and emulator.model.mf == 0
    assert emulator.safe_stop_received()


def test_start_fails_when_the_motor_cannot_start(emulator, open_drive, motor) -> None:
    drive = open_drive(emulator)
    emulator.inject("under-voltage")
    config = SessionConfig(acknowledge_faults=True, watchdog_s=3.0)
    with pytest.raises(DriveError) as info:
        with DriveSession(drive, motor, config):
            pytest.fail("the session must not start")
    assert info.value.code == 51 and info.value.command == "MO=1"
    assert emulator.commands()[-3:] == ["TC=0", "MO=0", "MO"] and not emulator.motor_on


def test_limits_beyond_the_drive_are_refused(make_emulator, open_drive, motor) -> None:
    from trunkrs.hardware.emulator_model import DriveModelConfig

    emu = make_emulator(model=DriveModelConfig(max_current_a=0.8))  # PL[1] = 1 A > MC
    drive = open_drive(emu)
    with pytest.raises(MotorConfigError, match="exceeds the drive's MC"):
        DriveSession(drive, motor, SLOW_OK_SESSION).start()
    assert "MO=1" not in emu.commands() and not emu.motor_on


def test_limit_read_back_mismatch_is_a_fault(emulator, open_drive, motor, monkeypatch) -> None:
    original = emulator.model._assign

    def clipping(mn: str, index: int | None, value: float) -> None:
        original(mn, index, value / 2 if (mn, index) == ("PL", 1) else value)

    monkeypatch.setattr(emulator.model, "_assign", clipping)
    drive = open_drive(emulator)
    with pytest.raises(DriveFault, match="reads back"):
        DriveSession(drive, motor, SLOW_OK_SESSION).start()
    assert "MO=1" not in emulator.commands()


@pytest.mark.parametrize("fault", ["peak-current", "under-voltage"])
def test_drive_faults_during_a_run(emulator, open_drive, motor, fault: str) -> None:
    drive = open_drive(emulator)
    emulator.schedule_fault(fault, after_torque_commands=5)
    with pytest.raises(DriveFault, match="switched the motor off") as info:
        with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
            run_profile(session, ConstantTorque(0.03), 30.0, rate_hz=None, status_every=1)
    assert not info.value.faults.ok  # MF decoded into the error
    assert emulator.safe_stop_received()
    assert session.stop_report is not None and session.stop_report.motor_off_confirmed


@pytest.mark.parametrize("fault", ["mute", "slow"])
def test_silent_or_slow_drive_leaves_the_motor_off(make_emulator, open_drive, motor, fault) -> None:
    emu = make_emulator(slow_latency_s=0.12)
    drive = open_drive(emu, config=FAST_FAIL_DRIVE)
    emu.schedule_fault(fault, after_torque_commands=5)
    with pytest.raises(DriveTimeout):
        with DriveSession(drive, motor, FAST_FAIL_SESSION) as session:
            run_profile(session, ConstantTorque(0.03), 30.0, rate_hz=None)
    # the drive still executes what it receives: zero torque, then motor off
    assert emu.wait_for(lambda e: e.safe_stop_received(), timeout_s=20.0)


def test_dead_drive_raises_and_reports_unconfirmed_stop(make_emulator, open_drive, motor) -> None:
    emu = make_emulator()
    # generous until the drive dies, so that only the hang can end the run
    drive = open_drive(emu, config=DriveConfig(command_timeout_s=1.0, retries=1))
    emu.schedule_fault("hang", after_torque_commands=5)
    config = SessionConfig(watchdog_s=1.0, motor_on_timeout_s=0.3, stop_timeout_s=0.05)
    with pytest.raises(DriveTimeout) as info:
        with DriveSession(drive, motor, config) as session:
            run_profile(session, ConstantTorque(0.03), 30.0, rate_hz=None)
    report = session.stop_report
    assert report is not None and not report.motor_off_confirmed and report.errors
    assert any("NOT confirmed" in note for note in getattr(info.value, "__notes__", []))
    assert not session.active


def test_corrupted_bytes_during_a_run_are_recovered(emulator, open_drive, motor) -> None:
    drive = open_drive(emulator)
    emulator.schedule_fault("corrupt", after_torque_commands=5)
    with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
        summary = run_profile(session, ConstantTorque(0.03), 0.2, rate_hz=None)
    assert summary.samples > 5 and drive.resyncs >= 1
    assert emulator.safe_stop_received()


def test_ctrl_c_during_execution(emulator, open_drive, motor, tmp_path: Path) -> None:
    drive = open_drive(emulator)

    def interrupt(sample) -> None:
        if sample.t_s > 0 and len(emulator.torque_commands_a()) >= 10:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
            run_profile(
                session, ConstantTorque(0.03), 30.0, None, tmp_path / "r.csv", on_sample=interrupt
            )
    assert emulator.safe_stop_received()
    assert len(read_drive_log(tmp_path / "r.csv")["t_s"]) >= 9


def _sentinel_handler(signum, frame) -> None:
    raise AssertionError("the session's SIGTERM handler was not installed")


@pytest.fixture
def sentinel_sigterm():
    """A known SIGTERM handler before the test; the original one is restored after."""
    original = signal.signal(signal.SIGTERM, _sentinel_handler)
    yield
    signal.signal(signal.SIGTERM, original)


def test_sigterm_during_execution(emulator, open_drive, motor, sentinel_sigterm) -> None:
    drive = open_drive(emulator)

    def terminate(sample) -> None:
        if len(emulator.torque_commands_a()) >= 10:
            signal.raise_signal(signal.SIGTERM)

    with pytest.raises(SessionTerminated, match="SIGTERM"):
        with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
            run_profile(session, ConstantTorque(0.03), 30.0, None, on_sample=terminate)
    assert emulator.safe_stop_received()
    assert signal.getsignal(signal.SIGTERM) is _sentinel_handler  # handler restored


def test_signal_handlers_restored_after_a_clean_session(
    emulator, open_drive, motor, sentinel_sigterm
) -> None:
    drive = open_drive(emulator)
    sigint = signal.getsignal(signal.SIGINT)
    with DriveSession(drive, motor, SLOW_OK_SESSION):
        assert signal.getsignal(signal.SIGTERM) is not _sentinel_handler
    assert signal.getsignal(signal.SIGTERM) is _sentinel_handler
    assert signal.getsignal(signal.SIGINT) is sigint


def test_ctrl_c_during_the_stop_sequence_is_deferred(
    emulator, open_drive, motor, monkeypatch
) -> None:
    drive = open_drive(emulator)
    session = DriveSession(drive, motor, SLOW_OK_SESSION)
    original = drive.transact

    def interrupted(command, *args, **kwargs):
        if command == "TC=0":  # the stop sequence's first command
            signal.raise_signal(signal.SIGINT)
        return original(command, *args, **kwargs)

    with pytest.raises(KeyboardInterrupt):
        with session:
            monkeypatch.setattr(drive, "transact", interrupted)
    # the Ctrl-C did not cut the stop sequence short; it was raised after it
    assert emulator.safe_stop_received() and session.stop_report.motor_off_confirmed


def test_exception_in_user_code_stops_the_motor(emulator, open_drive, motor) -> None:
    drive = open_drive(emulator)
    with pytest.raises(ZeroDivisionError):
        with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
            session.step(0.05, 0.0)
            _ = 1 / 0
    assert emulator.safe_stop_received()


def test_watchdog_fires_when_the_drive_stops_answering(make_emulator, open_drive, motor) -> None:
    emu = make_emulator()
    # a 30 s command time-out: only the watchdog can end the blocked transaction quickly
    drive = open_drive(emu, config=DriveConfig(command_timeout_s=30.0, retries=0))
    emu.schedule_fault("mute", after_torque_commands=5)
    config = SessionConfig(watchdog_s=0.3, stop_timeout_s=0.05, motor_on_timeout_s=0.2)
    with pytest.raises(WatchdogTimeout, match="watchdog"):
        with DriveSession(drive, motor, config) as session:
            run_profile(session, ConstantTorque(0.03), 60.0, rate_hz=None)
    assert session.watchdog is not None and session.watchdog.tripped.is_set()
    assert emu.safe_stop_received()  # the watchdog's TC=0 / MO=0 reached the drive


def test_watchdog_fires_when_the_host_stops_commanding(emulator, open_drive, motor) -> None:
    drive = open_drive(emulator)
    config = SessionConfig(watchdog_s=0.2, stop_timeout_s=0.5, motor_on_timeout_s=1.0)
    with pytest.raises(WatchdogTimeout):
        with DriveSession(drive, motor, config) as session:
            session.step(0.03, 0.0)
            assert emulator.wait_for(lambda e: not e.motor_on, timeout_s=20.0)
            session.step(0.03, 0.1)  # the host wakes up: refused
    assert emulator.safe_stop_received()


def test_log_survives_an_exception_mid_run(emulator, open_drive, motor, tmp_path: Path) -> None:
    drive = open_drive(emulator)
    emulator.schedule_fault("peak-current", after_torque_commands=20)
    log = tmp_path / "run.csv"
    with pytest.raises(DriveFault):
        with DriveSession(drive, motor, SLOW_OK_SESSION) as session:
            run_profile(session, ConstantTorque(0.03), 30.0, None, log, status_every=1)
    rows = read_drive_log(log)
    assert len(rows["t_s"]) >= 19
    assert log.read_text().endswith("\n")  # no torn row
    assert emulator.safe_stop_received()


def test_stop_is_idempotent_and_session_not_reusable_while_active(emulator, open_drive, motor):
    drive = open_drive(emulator)
    session = DriveSession(drive, motor, SLOW_OK_SESSION)
    session.start()
    with pytest.raises(RuntimeError):
        session.start()
    assert session.stop().motor_off_confirmed
    n = len(emulator.commands())
    assert session.stop().motor_off_confirmed and len(emulator.commands()) == n
    with pytest.raises(RuntimeError):
        session.step(0.01, 0.0)
    time.sleep(0)  # nothing left running: the watchdog thread is closed
    assert session.watchdog is not None and session.watchdog._thread is None


@pytest.mark.parametrize("at", ["UM=1", "TC=0.00000", "MO"])
def test_ctrl_c_during_the_start_sequence(emulator, open_drive, motor, monkeypatch, at) -> None:
    drive = open_drive(emulator)
    original = drive.transact
    fired = []

    def interrupted(command, *args, **kwargs):
        if command == at and not fired and (at != "MO" or "MO=1" in emulator.commands()):
            fired.append(command)
            signal.raise_signal(signal.SIGINT)
        return original(command, *args, **kwargs)

    monkeypatch.setattr(drive, "transact", interrupted)
    session = DriveSession(drive, motor, SLOW_OK_SESSION)
    with pytest.raises(KeyboardInterrupt):
        with session:
            pytest.fail("the session must not start")
    assert fired and not session.active and not emulator.motor_on
    cmds = emulator.commands()
    # the stop sequence ran: TC=0 (refused with error 12 before UM=1, harmlessly), MO=0, MO
    assert "TC=0" in cmds[-6:] and cmds[-2:] == ["MO=0", "MO"]


def test_garbage_collector_paused_while_the_motor_is_on(emulator, open_drive, motor) -> None:
    import gc

    assert gc.isenabled()
    drive = open_drive(emulator)
    with pytest.raises(RuntimeError, match="user code"):
        with DriveSession(drive, motor, SLOW_OK_SESSION):
            assert not gc.isenabled()
            raise RuntimeError("user code")
    assert gc.isenabled() and not emulator.motor_on
    with DriveSession(drive, motor, SessionConfig(pause_gc=False, watchdog_s=1.0)):
        assert gc.isenabled()
    assert gc.isenabled()
