"""A byte-level Elmo drive emulator behind a real pseudo-terminal (``os.openpty``).

The driver talks to :attr:`DriveEmulator.device` exactly as to a USB-serial adapter. The emulator
echoes every received byte (while ``EO=1``), splits commands on CR or ``;`` (LF optional), answers
``value;`` / ``;`` and errors as ``<code-byte>?;`` (or ``<code-byte>;?`` with
``error_framing="manual"``), treats bytes >= 0x80 as UART errors (code 32), and runs the
:class:`~trunkrs.hardware.emulator_model.DriveModel` (limits, current clamping, first-order current
loop, a pluggable plant).

Fault injection, at once or after the n-th torque command received with the motor on
(:meth:`DriveEmulator.schedule_fault`):

- ``peak-current``: MF 0x8, motor off;  ``under-voltage``: MF 0x3000, motor off, cannot restart;
- ``mute``: keeps executing commands but sends nothing (a broken TX line);
- ``hang``: ignores everything (a dead drive);
- ``corrupt``: flips bit 5 of one byte in each of the next ``corrupt_count`` replies;
- ``slow``: replies after ``slow_latency_s``;
- ``stall``: the next reply only comes ``stall_s`` late (one stalled cycle).

Time: by default the emulator follows real time (``time.monotonic``, real reply delays). With
``EmulatorConfig.clock`` set to a :class:`~trunkrs.hardware.clock.VirtualClock`, its physics
follow that clock and every reply delay advances it instead of sleeping, so a run's timing is
deterministic (see :mod:`trunkrs.hardware.clock`).

Every executed command is recorded (:attr:`DriveEmulator.received`), so tests can prove what the
drive was told, e.g. that the last commands were ``TC=0`` and ``MO=0``."""

from __future__ import annotations

import errno
import os
import random
import select
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass, field

from trunkrs.hardware.clock import VirtualClock
from trunkrs.hardware.emulator_model import FAULTS as DRIVE_FAULTS
from trunkrs.hardware.emulator_model import DriveModel, DriveModelConfig
from trunkrs.hardware.plant import Plant

COMM_FAULTS = ("mute", "hang", "corrupt", "slow", "stall")
ALL_FAULTS = DRIVE_FAULTS + COMM_FAULTS
_MAX_LINE = 64
_SV_BLOCK_S = 0.3


@dataclass(frozen=True)
class Received:
    """One command line the emulator executed: its text, the monotonic time, the motor state
    before it, and the error code it produced (``None`` on success)."""

    text: str
    time_s: float
    motor_on_before: bool
    error: int | None


@dataclass
class EmulatorConfig:
    """Byte-level behaviour of the emulator (times in seconds)."""

    echo: bool = True
    """Initial EO."""
    error_framing: str = "body"
    """``"body"``: ``<code>?;`` (field-tested drivers); ``"manual"``: ``<code>;?``."""
    accept_lf: bool = False
    """Also accept LF as a command terminator."""
    latency_s: float = 0.0002
    """Delay between a command's terminator and its reply."""
    slow_latency_s: float = 0.3
    """Reply delay after a ``slow`` fault."""
    stall_s: float = 0.2
    """Extra delay of the one reply after a ``stall`` fault."""
    corrupt_count: int = 3
    """Replies corrupted after a ``corrupt`` fault."""
    seed: int = 0
    line_baud: int | None = None
    """If set, delay every byte sent by 10 bit times at this baud rate (8N1), so the emulator is
    as slow as a real RS-232 line; ``None`` (default) sends at pseudo-terminal speed."""
    model: DriveModelConfig = field(default_factory=DriveModelConfig)
    clock: VirtualClock | None = None
    """``None``: real time; a :class:`VirtualClock`: deterministic time (see the module
    docstring)."""


class DriveEmulator:
    """The emulator; a context manager that starts it on entry and stops it on exit.

    ``plant`` is any :class:`~trunkrs.hardware.plant.Plant` (default: one inertia with damping)."""

    def __init__(self, config: EmulatorConfig | None = None, plant: Plant | None = None) -> None:
        self.config = config or EmulatorConfig()
        if self.config.error_framing not in ("body", "manual"):
            raise ValueError(
                f"error_framing must be 'body' or 'manual', not {self.config.error_framing!r}"
            )
        self.model = DriveModel(self.config.model, plant)
        self.model.eo = int(self.config.echo)
        self.received: list[Received] = []
        self.bare_terminators = 0
        self.internal_errors: list[str] = []
        """Exceptions raised by the model or the plant while executing a command (answered as
        error 19); empty in a healthy emulator."""
        self.uart_errors = 0
        self.mute = False
        self.hang = False
        self.latency_s = self.config.latency_s
        self._corrupt_left = 0
        self._stall_next = False
        self._rng = random.Random(self.config.seed)
        self._scheduled: list[tuple[int, str]] = []
        self._tc_with_motor_on = 0
        self._cond = threading.Condition()
        self._master = -1
        self._slave = -1
        self._wake_r, self._wake_w = -1, -1
        self._thread: threading.Thread | None = None
        self._running = False
        self.device = ""
        """Path of the pseudo-terminal to open with the driver (set by :meth:`start`)."""

    # ------------------------------------------------------------------------------ lifecycle
    def start(self) -> str:
        """Open the pseudo-terminal, start serving, return the device path."""
        if self._running:
            return self.device
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self._master, False)
        self.device = os.ttyname(self._slave)
        self._wake_r, self._wake_w = os.pipe()
        self._running = True
        self._thread = threading.Thread(target=self._serve, name="drive-emulator", daemon=True)
        self._thread.start()
        return self.device

    def stop(self) -> None:
        """Stop serving and close every descriptor (idempotent)."""
        if not self._running:
            return
        self._running = False
        os.write(self._wake_w, b"x")
        if self._thread is not None:
            self._thread.join(timeout=10)
        for fd in (self._master, self._slave, self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass
        self._master = self._slave = self._wake_r = self._wake_w = -1

    def __enter__(self) -> DriveEmulator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # --------------------------------------------------------------------------------- faults
    def inject(self, fault: str) -> None:
        """Inject a fault now (see the module docstring for the names)."""
        with self._cond:
            self._inject_locked(fault)

    def schedule_fault(self, fault: str, after_torque_commands: int) -> None:
        """Inject ``fault`` right after the n-th further ``TC=`` command received while the motor
        is on (deterministic, independent of timing)."""
        if fault not in ALL_FAULTS:
            raise ValueError(f"unknown fault {fault!r}; choose from {ALL_FAULTS}")
        with self._cond:
            self._scheduled.append((self._tc_with_motor_on + after_torque_commands, fault))

    def clear_faults(self) -> None:
        """Undo every fault: answer again, normal latency, supply restored (MF stays latched)."""
        with self._cond:
            self.mute = self.hang = False
            self.latency_s = self.config.latency_s
            self._corrupt_left = 0
            self._stall_next = False
            self.model.clear_faults()

    def _inject_locked(self, fault: str) -> None:
        if fault in DRIVE_FAULTS:
            self.model.inject_fault(fault)
        elif fault == "mute":
            self.mute = True
        elif fault == "hang":
            self.hang = True
        elif fault == "corrupt":
            self._corrupt_left = self.config.corrupt_count
        elif fault == "slow":
            self.latency_s = self.config.slow_latency_s
        elif fault == "stall":
            self._stall_next = True
        else:
            raise ValueError(f"unknown fault {fault!r}; choose from {ALL_FAULTS}")

    # ----------------------------------------------------------------------------- inspection
    def commands(self) -> list[str]:
        """The texts of every executed command, in order."""
        with self._cond:
            return [r.text for r in self.received]

    def torque_commands_a(self) -> list[float]:
        """Every current value received in a ``TC=`` command (accepted or not), A."""
        out = []
        for text in self.commands():
            if text.upper().startswith("TC="):
                try:
                    out.append(float(text[3:]))
                except ValueError:
                    pass
        return out

    @property
    def motor_on(self) -> bool:
        """True while the emulated power stage is on (MO=1)."""
        with self._cond:
            return self.model.mo == 1

    def wait_for(self, predicate: Callable[[DriveEmulator], bool], timeout_s: float = 10.0) -> bool:
        """Wait until ``predicate(self)`` holds (checked after each command); False on timeout."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while True:
                if predicate(self):
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(min(left, 0.05))

    def safe_stop_received(self) -> bool:
        """True if, after the last motor-on command, the drive got ``TC=0`` and then ``MO=0``,
        and the motor is off now."""
        texts = self.commands()
        last_on = max((i for i, t in enumerate(texts) if t.upper() == "MO=1"), default=-1)
        tail = [t.upper() for t in texts[last_on + 1 :]]
        try:
            tc0 = next(i for i, t in enumerate(tail) if t.startswith("TC=") and float(t[3:]) == 0)
        except StopIteration:
            return False
        return "MO=0" in tail[tc0 + 1 :] and not self.motor_on

    # ----------------------------------------------------------------------------------- time
    def now(self) -> float:
        """The emulator's time, s: ``time.monotonic()`` or the virtual clock's."""
        clock = self.config.clock
        return time.monotonic() if clock is None else clock.now()

    def _wait(self, dt_s: float) -> None:
        clock = self.config.clock
        if clock is None:
            time.sleep(dt_s)
        else:
            clock.advance(dt_s)

    # ------------------------------------------------------------------------------ byte loop
    def _serve(self) -> None:
        line = bytearray()
        line_error = False
        while self._running:
            try:
                ready, _, _ = select.select([self._master, self._wake_r], [], [], 0.1)
            except OSError:
                break
            if self._wake_r in ready or not self._running:
                break
            if not ready:
                continue
            try:
                data = os.read(self._master, 4096)
            except BlockingIOError:
                continue
            except OSError as exc:
                if exc.errno == errno.EIO:  # no slave open right now
                    time.sleep(0.01)
                    continue
                break
            out = bytearray()
            hang, echo = self._byte_mode()
            for byte in data:
                if hang:
                    continue
                if echo:
                    out.append(byte)
                if byte == 0x0D or byte == 0x3B or (byte == 0x0A and self.config.accept_lf):
                    self._flush(out)
                    out.clear()
                    reply = self._finish_line(bytes(line), line_error)
                    line.clear()
                    line_error = False
                    if reply:
                        self._send(reply)
                    hang, echo = self._byte_mode()  # the command may have changed EO
                elif byte >= 0x80:
                    line_error = True
                    with self._cond:
                        self.uart_errors += 1
                elif len(line) < _MAX_LINE:
                    line.append(byte)
                else:
                    line_error = True
            self._flush(out)

    def _byte_mode(self) -> tuple[bool, bool]:
        """(hang, echo) for the next received bytes."""
        with self._cond:
            return self.hang, self.model.eo == 1 and not self.mute

    def _finish_line(self, raw: bytes, uart_error: bool) -> bytes:
        """Execute one received line; returns the framed reply (empty for no reply)."""
        text = raw.decode("ascii", errors="replace").strip()
        with self._cond:
            now = self.now()
            if not text and not uart_error:
                self.bare_terminators += 1
                self._cond.notify_all()
                return b""
            motor_on = self.model.mo == 1
            if uart_error:
                code: int | None = 32 if len(raw) < _MAX_LINE else 97
                self.model.ec = code
                body = None
            else:
                try:
                    body, code = self.model.execute(text, now)
                except Exception as exc:  # noqa: BLE001 - a plant or model bug must not kill serving
                    self.internal_errors.append(f"{text!r}: {exc!r}")
                    body, code = None, 19
            self.received.append(Received(text, now, motor_on, code))
            if text.upper().startswith("TC=") and motor_on:
                self._tc_with_motor_on += 1
                due = [f for n, f in self._scheduled if n <= self._tc_with_motor_on]
                self._scheduled = [(n, f) for n, f in self._scheduled if n > self._tc_with_motor_on]
                for fault in due:
                    self._inject_locked(fault)
            latency, mute = self.latency_s, self.mute
            if self._stall_next:
                latency += self.config.stall_s
                self._stall_next = False
            slow_command = text.upper()[:2] in ("SV", "LD") and code is None
            self._cond.notify_all()
        if mute:
            return b""
        if slow_command:
            self._wait(_SV_BLOCK_S)
        elif latency > 0:
            self._wait(latency)
        if code is None:
            reply = (body or "").encode("ascii", errors="replace") + b";"
        elif self.config.error_framing == "manual":
            reply = bytes([code & 0xFF]) + b";?"
        else:
            reply = bytes([code & 0xFF]) + b"?;"
        return reply

    def _send(self, reply: bytes) -> None:
        with self._cond:
            if self.hang or self.mute:
                return
            if self._corrupt_left > 0:
                self._corrupt_left -= 1
                buf = bytearray(reply)
                if len(buf) > 1:
                    buf[self._rng.randrange(len(buf) - 1)] ^= 0x20
                reply = bytes(buf)
        self._flush(reply)

    def _flush(self, data: bytes | bytearray) -> None:
        if not data:
            return
        if self.config.line_baud:
            self._wait(len(data) * 10.0 / self.config.line_baud)
        try:
            os.write(self._master, bytes(data))
        except (BlockingIOError, OSError):
            pass  # nobody reads: drop, as a UART would


__all__ = ["ALL_FAULTS", "COMM_FAULTS", "DriveEmulator", "EmulatorConfig", "Received"]
