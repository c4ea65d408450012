"""``DriveSession``: run the motor safely. The context manager is the normal way to use it::

    with ElmoDrive.open(port) as drive, DriveSession(drive, load_motor()) as session:
        run_profile(session, ConstantTorque(0.03), duration_s=0.5, rate_hz=200)

Start sequence: motor off (confirmed), check SR/MF, torque mode (UM=1, read back), set and read back
PL[2], PL[1] and CL[1] (checked against MC), TC=0, motor on (polled until confirmed).
Stop sequence: TC=0, MO=0, poll until MO reads 0. The stop sequence runs on every exit path: normal
end, any exception (a lost line included: whatever the port raises, the raw ``TC=0\rMO=0\r`` is
written), time-out, drive fault, Ctrl-C, every catchable ending or stopping signal (turned into
:class:`SessionTerminated`, see :mod:`trunkrs.hardware.signals`), and interpreter exit
(``atexit``) for a session left open. While it runs, those signals are held back so they cannot
cut it short. A host watchdog thread switches the motor off when no transaction succeeds for
``SessionConfig.watchdog_s``, and the drive guardian (:mod:`trunkrs.hardware.guardian`), a
separate process, does the same when the whole host process is frozen (SIGSTOP) or killed
(SIGKILL). While the motor is on, Python's cyclic garbage collector is paused
(``SessionConfig.pause_gc``): a full collection in a large process holds the interpreter for a
time comparable to the watchdog interval.

Not covered, by nature: a power loss of the host, or killing the guardian too, leave the drive at
its last command (within its own PL/CL current limits)."""

from __future__ import annotations

import atexit
import gc
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from types import TracebackType

from trunkrs.hardware import protocol
from trunkrs.hardware.drive import ElmoDrive, expect_empty
from trunkrs.hardware.errors import (
    DriveConnectionError,
    DriveError,
    DriveFault,
    DriveProtocolError,
    DriveTimeout,
    MotorConfigError,
)
from trunkrs.hardware.guardian import DriveGuardian
from trunkrs.hardware.motor import MotorModel
from trunkrs.hardware.signals import TerminationHandlers, deferred_signals, exception_for_signal
from trunkrs.hardware.watchdog import HostWatchdog

_STOP_ERRORS = (Exception,)
"""The stop sequence goes on whatever a step raises (a lost line raises termios.error, which is
neither a HardwareError nor an OSError)."""


@dataclass(frozen=True)
class SessionConfig:
    """Safety settings (times in seconds).

    ``watchdog_s``: the host watchdog interval (``None`` disables it — not recommended);
    ``motor_on_timeout_s``: how long MO=1 / MO=0 may take to be confirmed; ``stop_timeout_s``: the
    per-command time-out in the stop sequence; ``acknowledge_faults``: start even if MF reports a
    latched fault (MO=1 clears it); ``echo``: switch the drive's echo on/off at start (``None``
    keeps it); ``handle_signals``: turn SIGTERM/SIGHUP into :class:`SessionTerminated`;
    ``pause_gc``: collect garbage before the motor goes on and pause the cyclic collector until
    it is off again (reference counting still frees memory), so that no collection pause stalls
    the control loop; ``guardian``: with a watchdog, also start the drive guardian process,
    which stops the motor when the whole host process is frozen or killed."""

    watchdog_s: float | None = 0.25
    motor_on_timeout_s: float = 0.5
    stop_timeout_s: float = 0.1
    acknowledge_faults: bool = False
    echo: bool | None = None
    handle_signals: bool = True
    pause_gc: bool = True
    guardian: bool = True


@dataclass(frozen=True)
class Sample:
    """One control-loop sample. ``t_s`` is the time since the start of the run at which the cycle
    began (just before ``TC`` was sent); ``tc_acked_s`` the time at which the drive acknowledged
    that ``TC`` (NaN if not measured). The drive applied the new current in between."""

    t_s: float
    torque_request_nm: float
    current_command_a: float
    current_measured_a: float
    position_counts: int
    velocity_counts_per_s: int
    torque_command_nm: float
    torque_measured_nm: float
    angle_rad: float
    omega_rad_per_s: float
    tc_acked_s: float = math.nan


@dataclass
class StopReport:
    """What the stop sequence achieved."""

    torque_zeroed: bool = False
    motor_off_sent: bool = False
    motor_off_confirmed: bool = False
    raw_stop_written: bool | None = None
    """``None``: not needed; True/False: the raw ``TC=0\rMO=0\r`` fallback was (not) written."""
    errors: list[str] = field(default_factory=list)

    def describe(self) -> str:
        """One line for the user: confirmed, or what was tried and failed."""
        if self.motor_off_confirmed:
            return "motor off (confirmed by the drive)"
        if self.raw_stop_written is False:
            raw = "the raw TC=0/MO=0 could not even be written: the line is lost"
        else:
            raw = "the raw TC=0/MO=0 was written but not answered"
        return (
            f"WARNING: motor off NOT confirmed by the drive ({raw}; switch the drive's power "
            "off): " + "; ".join(self.errors)
        )

    def to_dict(self) -> dict[str, object]:
        """JSON-ready."""
        return {
            "motor_off_confirmed": self.motor_off_confirmed,
            "torque_zeroed": self.torque_zeroed,
            "motor_off_sent": self.motor_off_sent,
            "raw_stop_written": self.raw_stop_written,
            "errors": list(self.errors),
        }


class DriveSession:
    """A safe motor session on an open :class:`ElmoDrive` (see the module docstring)."""

    def __init__(
        self, drive: ElmoDrive, motor: MotorModel, config: SessionConfig | None = None
    ) -> None:
        self.drive = drive
        self.motor = motor
        self.config = config or SessionConfig()
        self.active = False
        self.max_current_a: float | None = None
        self.stop_report: StopReport | None = None
        self.watchdog: HostWatchdog | None = None
        self.guardian: DriveGuardian | None = None
        self._signals = TerminationHandlers()
        self._pending_signals: list[int] = []
        self._gc_paused = False

    # -------------------------------------------------------------------------- start / stop
    def start(self) -> None:
        """Run the start sequence; on any failure (or Ctrl-C) the stop sequence runs and the
        error propagates."""
        if self.active:
            raise RuntimeError("session already started")
        self.active = True
        atexit.register(self._atexit_stop)
        if self.config.handle_signals:
            self._signals.install()
        if self.config.pause_gc and gc.isenabled():
            gc.collect()
            gc.disable()
            self._gc_paused = True
        try:
            self._start_sequence()
        except BaseException:
            self.stop()
            raise

    def _start_guardian(self) -> None:
        if self.config.watchdog_s is None or not self.config.guardian:
            return
        try:
            fd = self.drive.fileno()
        except Exception as exc:  # noqa: BLE001 - a port without a descriptor cannot be guarded
            raise DriveConnectionError(
                f"the drive guardian needs the port's file descriptor: {exc}"
            ) from None
        self.guardian = DriveGuardian(fd, self.config.watchdog_s)
        self.guardian.start()
        self.drive.heartbeat = self.guardian.beat

    def _start_sequence(self) -> None:
        drive, motor = self.drive, self.motor
        self._start_guardian()
        drive.transact("MO=0", expect_empty)
        self._wait_motor_state(0)
        drive.assign("HX", 0)
        if self.config.echo is not None:
            drive.set_echo(self.config.echo)
        drive.version = drive.query("VR")
        status, faults = drive.status(), drive.faults()
        if (status.faulted or not faults.ok) and not self.config.acknowledge_faults:
            raise DriveFault(
                f"the drive reports a fault before start: {status}; {faults} "
                "(fix the cause; acknowledge_faults / --clear-faults starts anyway;"
                " MO=1 clears MF)",
                status,
                faults,
            )
        drive.assign("UM", 1)
        if drive.query_int("UM") != 1:
            raise DriveFault("the drive did not enter torque mode (UM reads back != 1)", status)
        mc = drive.query_float("MC")
        self.max_current_a = mc
        if motor.peak_current_a > mc:
            raise MotorConfigError(
                f"peak_current_a = {motor.peak_current_a} A exceeds the drive's MC = {mc} A"
            )
        if motor.continuous_current_a > mc / 2:
            raise MotorConfigError(
                f"continuous_current_a = {motor.continuous_current_a} A exceeds MC/2 = {mc / 2} A"
            )
        self._set_and_check("PL", 2, motor.peak_duration_s)
        self._set_and_check("PL", 1, motor.peak_current_a)
        self._set_and_check("CL", 1, motor.continuous_current_a)
        drive.set_current_a(0.0, motor.current_limit_a)
        if self.guardian is not None:
            self.guardian.arm()
        drive.assign("MO", 1)
        self._wait_motor_state(1)
        status = drive.status()
        if not status.motor_on or status.faulted:
            raise DriveFault(f"the motor did not switch on cleanly: {status}", status)
        if self.config.watchdog_s is not None:
            self.watchdog = HostWatchdog(drive, self.config.watchdog_s)
            self.watchdog.arm()

    def _set_and_check(self, mnemonic: str, index: int, value: float) -> None:
        self.drive.assign(mnemonic, value, index)
        back = self.drive.query_float(mnemonic, index)
        sent = float(protocol.format_value(value))
        if not math.isclose(back, sent, rel_tol=1e-4, abs_tol=1e-4):
            raise DriveFault(
                f"{mnemonic}[{index}] reads back {back} after setting {sent}; limits not in force"
            )

    def _wait_motor_state(self, wanted: int, timeout_s: float | None = None) -> None:
        timeout = self.config.motor_on_timeout_s if timeout_s is None else timeout_s
        deadline = time.monotonic() + timeout
        while True:
            value = self.drive.query_int("MO")
            if value == wanted:
                return
            if time.monotonic() > deadline:
                raise DriveFault(f"MO reads {value}, not {wanted}, after {timeout:g} s")
            time.sleep(0.01)

    def stop(self) -> StopReport:
        """Run the stop sequence (best effort, never raises); returns a :class:`StopReport`.
        Idempotent: a stopped session returns its last report."""
        if not self.active:
            return self.stop_report or StopReport(motor_off_confirmed=True)
        pending: list[int] = []
        report = StopReport()
        with deferred_signals(pending):
            if self.watchdog is not None:
                self.watchdog.close()
            self.drive.clear_abort()
            timeout, retries = self.config.stop_timeout_s, 1
            try:
                self.drive.transact("TC=0", expect_empty, timeout_s=timeout, retries=retries)
                report.torque_zeroed = True
            except _STOP_ERRORS as exc:
                report.errors.append(f"TC=0: {exc}")
                report.raw_stop_written = self.drive.emergency_stop()
            try:
                self.drive.transact("MO=0", expect_empty, timeout_s=timeout, retries=retries)
                report.motor_off_sent = True
            except _STOP_ERRORS as exc:
                report.errors.append(f"MO=0: {exc}")
                written = self.drive.emergency_stop()
                report.raw_stop_written = bool(report.raw_stop_written or written)
            deadline = time.monotonic() + self.config.motor_on_timeout_s
            while True:
                try:
                    mo = self.drive.transact("MO", protocol.parse_int, timeout_s=timeout, retries=0)
                    if mo == 0:
                        report.motor_off_confirmed = True
                        break
                except _STOP_ERRORS as exc:
                    polls_failed = sum(e.startswith("MO?") for e in report.errors)
                    if polls_failed < 2:
                        report.errors.append(f"MO?: {exc}")
                if time.monotonic() > deadline:
                    break
                time.sleep(0.01)
            if self.guardian is not None:
                self.drive.heartbeat = None
                self.guardian.close()
                self.guardian = None
            self.active = False
            self.stop_report = report
            if self._gc_paused:
                gc.enable()
                self._gc_paused = False
            atexit.unregister(self._atexit_stop)
        # Signals held since the first one raised count as arrived during the stop sequence.
        pending[:0] = self._signals.held
        self._signals.held.clear()
        self._signals.restore()  # after deferred_signals has put its own handlers back
        self._pending_signals = pending
        return report

    def _atexit_stop(self) -> None:
        if self.active:
            self.stop()

    def __enter__(self) -> DriveSession:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        report = self.stop()
        pending = self._pending_signals
        if exc is not None:
            if not report.motor_off_confirmed and hasattr(exc, "add_note"):
                exc.add_note("WARNING: motor off NOT confirmed: " + "; ".join(report.errors))
            return
        if not report.motor_off_confirmed:
            raise DriveTimeout(
                "could not confirm that the motor is off: " + "; ".join(report.errors)
            )
        if pending:
            raise exception_for_signal(pending[0])

    # -------------------------------------------------------------------------- control loop
    def check(self) -> None:
        """Raise a signal held since an earlier one (see
        :class:`~trunkrs.hardware.signals.TerminationHandlers`), or the watchdog's error if it
        tripped."""
        self._signals.raise_held()
        if self.watchdog is not None and self.watchdog.tripped.is_set():
            assert self.watchdog.trip_error is not None
            raise self.watchdog.trip_error

    def step(self, torque_nm: float, t_s: float, now: Callable[[], float] | None = None) -> Sample:
        """Command the output torque ``torque_nm`` (N·m; mapped to current and clamped on the host)
        and read IQ, PX and VX. ``t_s`` is stored in the sample; ``now`` (the run's clock, same
        origin as ``t_s``) times the drive's acknowledgement of ``TC``."""
        if not self.active:
            raise RuntimeError("the session is not started")
        self.check()
        motor, drive = self.motor, self.drive
        sent_a = drive.set_current_a(motor.command_current_a(torque_nm), motor.current_limit_a)
        tc_acked_s = now() if now is not None else math.nan
        iq_a = drive.query_float("IQ")
        px = drive.query_int("PX")
        vx = drive.query_int("VX")
        return Sample(
            t_s=t_s,
            torque_request_nm=torque_nm,
            current_command_a=sent_a,
            current_measured_a=iq_a,
            position_counts=px,
            velocity_counts_per_s=vx,
            torque_command_nm=motor.torque_for_current_nm(sent_a),
            torque_measured_nm=motor.torque_for_current_nm(iq_a),
            angle_rad=motor.counts_to_angle_rad(px),
            omega_rad_per_s=motor.counts_per_s_to_rad_per_s(vx),
            tc_acked_s=tc_acked_s,
        )

    def check_status(self) -> protocol.DriveStatus:
        """Read SR; raise :class:`DriveFault` (with SR and MF decoded) if the motor is no longer on
        or the drive reports a fault."""
        self.check()
        status = self.drive.status()
        if status.motor_on and not status.faulted:
            return status
        try:
            faults: protocol.MotorFaults | None = self.drive.faults()
        except (DriveError, DriveTimeout, DriveProtocolError):
            faults = None
        reason = "switched the motor off" if not status.motor_on else "reports a fault"
        raise DriveFault(f"the drive {reason}: {status}; {faults}", status, faults)

    def zero_torque(self) -> None:
        """Command zero current (motor stays on)."""
        self.drive.set_current_a(0.0, self.motor.current_limit_a)


__all__ = ["DriveSession", "Sample", "SessionConfig", "StopReport"]
