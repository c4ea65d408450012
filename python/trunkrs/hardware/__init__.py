"""trunkrs.hardware: drive the base motor through an Elmo drive in current (torque) mode.

- :class:`ElmoDrive` — the ASCII protocol over RS-232 (pyserial): echo, both error framings,
  ``EC`` look-up, resynchronisation, per-command time-outs, baud-rate auto-detection.
- :class:`DriveSession` — the safe session (start/stop sequences on every exit path, host watchdog).
- :class:`MotorModel` / :func:`load_motor` — torque <-> current and counts <-> angle from a
  ``motor.toml`` (a conservative default is bundled).
- :func:`run_profile` — execute a constant or piecewise-linear torque profile at a control rate,
  logging to a crash-safe CSV; :func:`profile_from_log` replays a log as a torque profile.
- :mod:`trunkrs.hardware.emulator` — a byte-level drive emulator on a pseudo-terminal, with faults.

See ``docs/hardware.md``."""

from __future__ import annotations

from typing import TYPE_CHECKING

from trunkrs._lazy import lazy_names

if TYPE_CHECKING:
    from trunkrs.hardware.drive import DriveConfig, ElmoDrive
    from trunkrs.hardware.errors import (
        DriveConnectionError,
        DriveError,
        DriveFault,
        DriveProtocolError,
        DriveTimeout,
        MotorConfigError,
        ProfileError,
        SessionTerminated,
        WatchdogTimeout,
    )
    from trunkrs.hardware.execute import RunSummary, run_profile
    from trunkrs.hardware.log import DriveLogWriter, profile_from_log, read_drive_log
    from trunkrs.hardware.motor import MotorModel, default_motor_path, load_motor
    from trunkrs.hardware.plant import InertiaDampingPlant, Plant
    from trunkrs.hardware.profile import (
        ConstantTorque,
        PiecewiseLinearTorque,
        load_profile,
        piecewise_toml,
    )
    from trunkrs.hardware.protocol import DriveStatus, MotorFaults, decode_mf
    from trunkrs.hardware.session import DriveSession, Sample, SessionConfig, StopReport

# Each name's module, imported on first use: `import trunkrs.hardware.errors` (as the command
# line's parser does) must not load pyserial and the drive session.
_MODULE_OF = {
    "ConstantTorque": "profile",
    "DriveConfig": "drive",
    "DriveConnectionError": "errors",
    "DriveError": "errors",
    "DriveFault": "errors",
    "DriveLogWriter": "log",
    "DriveProtocolError": "errors",
    "DriveSession": "session",
    "DriveStatus": "protocol",
    "DriveTimeout": "errors",
    "ElmoDrive": "drive",
    "InertiaDampingPlant": "plant",
    "MotorConfigError": "errors",
    "MotorFaults": "protocol",
    "MotorModel": "motor",
    "PiecewiseLinearTorque": "profile",
    "Plant": "plant",
    "ProfileError": "errors",
    "RunSummary": "execute",
    "Sample": "session",
    "SessionConfig": "session",
    "SessionTerminated": "errors",
    "StopReport": "session",
    "WatchdogTimeout": "errors",
    "decode_mf": "protocol",
    "default_motor_path": "motor",
    "load_motor": "motor",
    "load_profile": "profile",
    "piecewise_toml": "profile",
    "profile_from_log": "log",
    "read_drive_log": "log",
    "run_profile": "execute",
}


__getattr__, __dir__ = lazy_names(__name__, _MODULE_OF, globals())

__all__ = [
    "ConstantTorque",
    "DriveConfig",
    "DriveConnectionError",
    "DriveError",
    "DriveFault",
    "DriveLogWriter",
    "DriveProtocolError",
    "DriveSession",
    "DriveStatus",
    "DriveTimeout",
    "ElmoDrive",
    "InertiaDampingPlant",
    "MotorConfigError",
    "MotorFaults",
    "MotorModel",
    "PiecewiseLinearTorque",
    "Plant",
    "ProfileError",
    "RunSummary",
    "Sample",
    "SessionConfig",
    "SessionTerminated",
    "StopReport",
    "WatchdogTimeout",
    "decode_mf",
    "default_motor_path",
    "load_motor",
    "load_profile",
    "piecewise_toml",
    "profile_from_log",
    "read_drive_log",
    "run_profile",
]
