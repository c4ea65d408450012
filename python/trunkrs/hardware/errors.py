"""Typed errors of the motor drive. Every one is a :class:`trunkrs.errors.HardwareError`, so
the ``trunkrs`` command line prints it after the motor is switched off, and exits with status 2
for a bad motor file or profile (input) and 4 for a drive fault or time-out."""

from __future__ import annotations

from trunkrs.errors import EXIT_INTERRUPTED, HardwareError


class MotorConfigError(HardwareError, ValueError):
    """A motor file or a drive limit is invalid; the message names the key and the value."""


class ProfileError(HardwareError, ValueError):
    """A torque profile or a drive log cannot be used (bad times/values, NaN torque, empty log)."""


class DriveError(HardwareError):
    """The drive rejected a command. ``code`` is the drive's error code (queried with ``EC``),
    ``meaning`` its description and ``command`` the command that failed."""

    def __init__(self, code: int | None, meaning: str, command: str) -> None:
        self.code = code
        self.meaning = meaning
        self.command = command
        code_text = "?" if code is None else str(code)
        super().__init__(f"drive rejected {command!r}: error {code_text} ({meaning})")


class DriveTimeout(HardwareError, TimeoutError):  # noqa: N818
    """The drive did not answer a command within its time-out (after the retries)."""

    def __init__(self, message: str, command: str | None = None) -> None:
        self.command = command
        super().__init__(message)


class WatchdogTimeout(DriveTimeout):
    """The host watchdog switched the motor off: no transaction succeeded for its interval."""


class DriveProtocolError(HardwareError):
    """The drive's replies could not be understood (garbage, wrong echo) even after resyncing."""

    def __init__(self, message: str, command: str | None = None, raw: bytes = b"") -> None:
        self.command = command
        self.raw = raw
        super().__init__(message)


class DriveConnectionError(HardwareError):
    """The serial port cannot be opened, written or read (unplugged, wrong path, busy)."""


class DriveFault(HardwareError):  # noqa: N818
    """The drive reports a fault (status register ``SR`` / motor-fault register ``MF``) or switched
    the motor off by itself. ``status`` and ``faults`` are the decoded registers (may be ``None``
    when the drive could not be read)."""

    def __init__(self, message: str, status: object | None = None, faults: object | None = None):
        self.status = status
        self.faults = faults
        super().__init__(message)


class SessionTerminated(HardwareError):  # noqa: N818
    """A signal (SIGTERM, SIGHUP, SIGQUIT, SIGUSR1, SIGTSTP, ...; see
    :mod:`trunkrs.hardware.signals`) arrived during a drive session; the stop sequence ran.
    ``signal_name`` names it."""

    exit_status = EXIT_INTERRUPTED

    def __init__(self, signal_name: str) -> None:
        self.signal_name = signal_name
        if signal_name in ("SIGTSTP", "SIGTTIN", "SIGTTOU"):
            text = (
                f"received {signal_name} (a request to suspend): the motor was switched off "
                "before the process stopped, and the run is not resumed"
            )
        elif signal_name == "SIGCONT":
            text = (
                "received SIGCONT while the motor was on: the process had been frozen (SIGSTOP) "
                "and continued; the motor was switched off and the run is not resumed"
            )
        else:
            text = f"received {signal_name}; motor switched off"
        super().__init__(text)


__all__ = [
    "DriveConnectionError",
    "DriveError",
    "DriveFault",
    "DriveProtocolError",
    "DriveTimeout",
    "MotorConfigError",
    "ProfileError",
    "SessionTerminated",
    "WatchdogTimeout",
]
