"""``ElmoDrive``: the Elmo two-letter ASCII interpreter over RS-232 with pyserial.

One command per transaction: clear stale input, write ``command + CR``, check and drop the echo
(when the drive echoes), read the reply up to ``;``, recognise both error framings (``<code>?;`` and
``<code>;?``), query ``EC`` on error and raise :class:`DriveError`. Garbage, a wrong echo or a
missing reply triggers a resynchronisation (flush, bare CR, drain) and a retry; after the retries a
:class:`DriveProtocolError` or :class:`DriveTimeout` is raised.

The driver is low level: it never switches the motor on by itself. Use
:class:`trunkrs.hardware.session.DriveSession` to run the motor safely."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import serial

try:  # POSIX: pyserial's flush and attribute calls raise termios.error, which is no OSError
    from termios import error as _TermiosError  # noqa: N812
except ImportError:  # pragma: no cover - not on POSIX

    class _TermiosError(Exception):  # type: ignore[no-redef]
        """Placeholder where termios does not exist."""


from trunkrs.hardware import protocol
from trunkrs.hardware.errors import (
    DriveConnectionError,
    DriveError,
    DriveProtocolError,
    DriveTimeout,
)

T = TypeVar("T")

DEFAULT_BAUDRATE = 19200
MIN_BAUDRATE, MAX_BAUDRATE = 300, 4_000_000
"""The baud rates :func:`check_baudrate` accepts (RS-232 adapters go up to a few Mbaud)."""
AUTODETECT_BAUDRATES: tuple[int, ...] = (19200, 57600, 115200, 38400, 9600)
SLOW_COMMANDS = {"SV": 1.5, "LD": 1.5}
"""Commands that block the drive's communication for a while, with their time-outs (s)."""
EMERGENCY_STOP_BYTES = b"TC=0\rMO=0\r"
PORT_ERRORS: tuple[type[BaseException], ...] = (serial.SerialException, OSError, _TermiosError)
"""What a serial port raises when the line is lost (an unplugged adapter, a closed pty)."""


@dataclass(frozen=True)
class DriveConfig:
    """Communication settings. Times are in seconds.

    ``command_timeout_s``: time-out of one attempt of one command; ``retries``: further attempts
    after a garbled or missing reply; ``resync_drain_s``: how long a resynchronisation listens for
    stray bytes; ``manual_error_peek_s``: how long to wait for the ``?`` that follows ``;`` in the
    manual error framing; ``poll_s``: granularity of the read loop (bounds how late an abort or a
    time-out is noticed, not the latency)."""

    command_timeout_s: float = 0.1
    retries: int = 3
    resync_drain_s: float = 0.01
    manual_error_peek_s: float = 0.002
    write_timeout_s: float = 0.5
    poll_s: float = 0.01


class _GarbledError(Exception):
    """Internal: a reply that cannot be understood (retry after resync)."""

    def __init__(self, message: str, raw: bytes) -> None:
        super().__init__(message)
        self.raw = raw


class _NoReplyError(Exception):
    """Internal: no complete reply before the deadline (retry after resync)."""


class ElmoDrive:
    """An Elmo drive on an open pyserial port.

    Create it with :meth:`open` (port path, baud rate or auto-detection), or wrap an already open
    ``serial.Serial``. The object is a context manager that closes the port. Transactions are
    serialised by a lock; :meth:`emergency_stop` and :meth:`abort` may be called from another thread
    (the host watchdog) while a transaction is blocked."""

    def __init__(self, port: serial.SerialBase, config: DriveConfig | None = None) -> None:
        self._port = port
        self.config = config or DriveConfig()
        self._port.timeout = self.config.poll_s
        self._port.write_timeout = self.config.write_timeout_s
        self._rx = bytearray()
        self._lock = threading.RLock()
        self._write_lock = threading.Lock()
        self._abort = threading.Event()
        self._abort_exc: BaseException | None = None
        self.echo: bool = True
        """Whether the drive echoes received characters (detected by :meth:`sync`)."""
        self.last_success_s: float = time.monotonic()
        """``time.monotonic()`` of the last successful transaction (read by the watchdog)."""
        self.version: str = ""
        self.transactions = 0
        self.resyncs = 0
        self.heartbeat: Callable[[], None] | None = None
        """Called after every successful transaction (the drive guardian's sign of life)."""

    # ----------------------------------------------------------------------------------- opening
    @classmethod
    def open(
        cls,
        device: str,
        baudrate: int = DEFAULT_BAUDRATE,
        *,
        autodetect: bool = False,
        candidates: Sequence[int] = AUTODETECT_BAUDRATES,
        config: DriveConfig | None = None,
    ) -> ElmoDrive:
        """Open ``device`` at 8N1, no flow control, exclusively (a second opener fails), and
        synchronise with the drive.

        With ``autodetect``, ``baudrate`` is tried first, then ``candidates``. Raises
        :class:`DriveConnectionError` if the port cannot be opened and :class:`DriveTimeout` if the
        drive does not answer."""
        try:
            port = serial.Serial(
                device,
                baudrate=baudrate,
                bytesize=serial.EIGHTBITS,
                parity=serial.PARITY_NONE,
                stopbits=serial.STOPBITS_ONE,
                xonxoff=False,
                rtscts=False,
                dsrdtr=False,
                timeout=0.01,
                exclusive=True,  # a second program must not command the same drive
            )
        except (*PORT_ERRORS, ValueError, OverflowError) as exc:
            raise DriveConnectionError(f"cannot open serial port {device!r}: {exc}") from None
        drive = cls(port, config)
        try:
            if autodetect:
                order = [baudrate] + [b for b in candidates if b != baudrate]
                drive.autodetect_baudrate(order)
            else:
                drive.sync()
        except BaseException:
            drive.close()
            raise
        return drive

    @property
    def port_name(self) -> str:
        """The serial device path."""
        return str(self._port.port)

    @property
    def baudrate(self) -> int:
        """The current baud rate of the port."""
        return int(self._port.baudrate)

    def close(self) -> None:
        """Close the serial port (does not touch the motor)."""
        try:
            self._port.close()
        except PORT_ERRORS:
            pass

    def fileno(self) -> int:
        """The port's file descriptor (for the drive guardian)."""
        return int(self._port.fileno())

    def _alive(self) -> None:
        self.last_success_s = time.monotonic()
        if self.heartbeat is not None:
            self.heartbeat()

    def __enter__(self) -> ElmoDrive:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------------------ sync, baud
    def sync(self, timeout_s: float | None = None) -> None:
        """Synchronise: flush, send bare terminators, then detect the echo setting with ``EO``."""
        timeout = self.config.command_timeout_s if timeout_s is None else timeout_s
        with self._lock:
            last: Exception | None = None
            for _ in range(1 + self.config.retries):
                self._resync()
                try:
                    self._write(b"EO" + protocol.CR)
                    deadline = time.monotonic() + timeout
                    body = self._read_reply_body(deadline)
                except _NoReplyError:
                    last = DriveTimeout(
                        f"no answer from the drive on {self.port_name} at {self.baudrate} baud",
                        "EO",
                    )
                    continue
                if body.startswith(b"EO\r"):
                    echo, value = True, body[3:]
                else:
                    echo, value = False, body
                if value in (b"0", b"1"):
                    self.echo = echo
                    self._alive()
                    return
                last = DriveProtocolError(f"unexpected reply {bytes(body)!r} to EO", "EO", body)
            assert last is not None
            raise last

    def autodetect_baudrate(self, candidates: Sequence[int] = AUTODETECT_BAUDRATES) -> int:
        """Try each baud rate until the drive answers; returns the rate found (and keeps it)."""
        tried = []
        for rate in candidates:
            self._port.baudrate = rate
            tried.append(rate)
            try:
                self.sync()
            except (DriveTimeout, DriveProtocolError):
                continue
            return rate
        raise DriveTimeout(f"no drive answered on {self.port_name} at any of {tried} baud")

    # ------------------------------------------------------------------------- transactions
    def transact(
        self,
        command: str,
        parse: Callable[[str], T] = str,  # type: ignore[assignment]
        timeout_s: float | None = None,
        retries: int | None = None,
    ) -> T:
        """Send one command and return its parsed reply body.

        ``parse`` turns the body text into a value; a body it rejects counts as garbage and is
        retried. Raises :class:`DriveError` (the drive answered with an error; code from ``EC``),
        :class:`DriveTimeout` or :class:`DriveProtocolError` (after the retries), or the exception
        given to :meth:`abort`."""
        if timeout_s is None:
            timeout_s = SLOW_COMMANDS.get(command[:2].upper(), self.config.command_timeout_s)
        attempts = 1 + (self.config.retries if retries is None else retries)
        with self._lock:
            last: Exception | None = None
            timeout_error: DriveTimeout | None = None
            for attempt in range(attempts):
                self._raise_if_aborted()
                if attempt:
                    self._resync()
                try:
                    body, failed = self._exchange(command, timeout_s)
                    if failed:
                        code = self._read_error_code() if command.upper() != "EC" else None
                        raise DriveError(code, protocol.error_meaning(code), command)
                    try:
                        value = parse(body.decode("ascii"))
                    except (ValueError, UnicodeDecodeError) as exc:
                        raise _GarbledError(f"cannot parse reply: {exc}", bytes(body)) from None
                except _GarbledError as exc:
                    last = DriveProtocolError(
                        f"garbled reply to {command!r}: {exc} (raw {exc.raw!r})", command, exc.raw
                    )
                    continue
                except _NoReplyError:
                    timeout_error = DriveTimeout(
                        f"no reply to {command!r} within {timeout_s:g} s "
                        f"({attempts} attempt(s)) on {self.port_name}",
                        command,
                    )
                    last = timeout_error
                    continue
                self._alive()
                self.transactions += 1
                return value
            self._raise_if_aborted()
            # Garbage after a time-out is most likely the late reply: report the time-out.
            error = timeout_error or last
            assert error is not None
            raise error

    def query(self, mnemonic: str, index: int | None = None) -> str:
        """Query a parameter; returns the raw reply text."""
        return self.transact(protocol.format_command(mnemonic, index))

    def query_int(self, mnemonic: str, index: int | None = None) -> int:
        """Query an integer parameter (MO, UM, PX, VX, SR, MF, EC, EO, HX)."""
        return self.transact(protocol.format_command(mnemonic, index), protocol.parse_int)

    def query_float(self, mnemonic: str, index: int | None = None) -> float:
        """Query a real parameter (IQ, ID, TC, PL, CL, MC; amperes or seconds)."""
        return self.transact(protocol.format_command(mnemonic, index), protocol.parse_float)

    def assign(self, mnemonic: str, value: float | int, index: int | None = None) -> None:
        """Assign a parameter (``MN[i]=v``). The torque command ``TC`` is refused here: use
        :meth:`set_current_a`, which clamps on the host."""
        if mnemonic.upper() == "TC":
            raise ValueError("set TC with set_current_a(), which clamps the current on the host")
        self.transact(protocol.format_command(mnemonic, index, value), expect_empty)

    def set_current_a(self, current_a: float, limit_a: float) -> float:
        """Command the torque current ``TC`` in amperes, clamped to ``±limit_a`` BEFORE formatting.
        Returns the value sent (formatting truncates toward zero, never past the clamp)."""
        if not (limit_a >= 0.0):
            raise ValueError(f"limit_a must be >= 0, got {limit_a!r}")
        if current_a != current_a:
            raise ValueError("the current command is NaN")
        clamped = max(-limit_a, min(limit_a, current_a))
        text = protocol.format_value(clamped)
        self.transact("TC=" + text, expect_empty)
        return float(text)

    def status(self) -> protocol.DriveStatus:
        """Read and decode the status register ``SR``."""
        return protocol.DriveStatus(self.query_int("SR"))

    def faults(self) -> protocol.MotorFaults:
        """Read and decode the motor-fault register ``MF``."""
        return protocol.decode_mf(self.query_int("MF"))

    def set_echo(self, on: bool) -> None:
        """Switch the drive's echo on or off (``EO``); the driver follows."""
        self.transact(f"EO={int(on)}", expect_empty)
        self.echo = on

    # ---------------------------------------------------------------------------- emergency
    def emergency_stop(self) -> bool:
        """Write ``TC=0`` and ``MO=0`` at once, bypassing the transaction lock (callable from any
        thread, while a transaction is blocked). Best effort: errors are swallowed; returns
        whether the bytes were handed to the port."""
        try:
            self._write(EMERGENCY_STOP_BYTES)
        except Exception:  # noqa: BLE001 - best effort by design
            return False
        return True

    def abort(self, exc: BaseException) -> None:
        """Make the current and every further transaction raise ``exc`` (until
        :meth:`clear_abort`), cancelling a blocked read. Thread-safe."""
        self._abort_exc = exc
        self._abort.set()
        try:
            self._port.cancel_read()
        except Exception:  # noqa: BLE001 - not every port type supports it
            pass

    def clear_abort(self) -> None:
        """Allow transactions again after :meth:`abort`."""
        self._abort.clear()
        self._abort_exc = None

    # ------------------------------------------------------------------------------- internals
    def _raise_if_aborted(self) -> None:
        if self._abort.is_set() and self._abort_exc is not None:
            raise self._abort_exc

    def _write(self, data: bytes) -> None:
        with self._write_lock:
            try:
                self._port.write(data)
            except serial.SerialTimeoutException:
                raise DriveTimeout(f"write to {self.port_name} timed out") from None
            except PORT_ERRORS as exc:
                raise DriveConnectionError(f"cannot write to {self.port_name}: {exc}") from None

    def _fill(self, deadline: float) -> None:
        """Read what is available into the receive buffer; raise _NoReplyError past the deadline."""
        if self._abort.is_set():
            self._raise_if_aborted()
        if time.monotonic() >= deadline:
            raise _NoReplyError
        try:
            chunk = self._port.read(1)
            if chunk:
                waiting = self._port.in_waiting
                if waiting:
                    chunk += self._port.read(waiting)
        except PORT_ERRORS as exc:
            raise DriveConnectionError(f"cannot read from {self.port_name}: {exc}") from None
        self._rx += chunk

    def _reset_input(self) -> None:
        self._rx.clear()
        try:
            self._port.reset_input_buffer()
        except PORT_ERRORS as exc:
            raise DriveConnectionError(f"cannot flush {self.port_name}: {exc}") from None

    def _resync(self) -> None:
        """Flush, send a bare terminator (echoed, otherwise ignored), drain stray bytes, flush."""
        self.resyncs += 1
        self._reset_input()
        self._write(protocol.CR)
        deadline = time.monotonic() + self.config.resync_drain_s
        while time.monotonic() < deadline:
            self._raise_if_aborted()
            try:
                chunk = self._port.read(max(1, self._port.in_waiting))
            except PORT_ERRORS as exc:
                raise DriveConnectionError(f"cannot read from {self.port_name}: {exc}") from None
            if not chunk:
                break
        self._reset_input()

    def _read_reply_body(self, deadline: float) -> bytes:
        """Bytes up to (not including) the next ``;``; a leading ``?`` (the tail of a manual-framed
        error) is dropped."""
        while True:
            while self._rx[:1] == protocol.ERROR_MARK:
                del self._rx[0]
            end = self._rx.find(protocol.REPLY_END)
            if end >= 0:
                body = bytes(self._rx[:end])
                del self._rx[: end + 1]
                return body
            self._fill(deadline)

    def _exchange(self, command: str, timeout_s: float) -> tuple[bytes, bool]:
        """One attempt: returns (body, is_error)."""
        data = command.encode("ascii") + protocol.CR
        self._reset_input()
        self._write(data)
        deadline = time.monotonic() + timeout_s
        if self.echo:
            while True:
                while self._rx[:1] == protocol.ERROR_MARK:
                    del self._rx[0]
                if len(self._rx) >= len(data):
                    break
                self._fill(deadline)
            echoed = bytes(self._rx[: len(data)])
            if echoed != data:
                raise _GarbledError(f"echo {echoed!r} does not match {data!r}", echoed)
            del self._rx[: len(data)]
        body = self._read_reply_body(deadline)
        failed = body.endswith(protocol.ERROR_MARK)
        if not failed:
            suspicious = protocol.looks_like_error_body(body, protocol.is_assignment(command))
            if suspicious and not self._rx:
                # Manual framing "<code>;?": the "?" should follow at once (short peek).
                peek = time.monotonic() + self.config.manual_error_peek_s
                try:
                    self._fill(min(peek, deadline))
                except _NoReplyError:
                    pass
            if self._rx[:1] == protocol.ERROR_MARK:
                failed = True
                del self._rx[0]
            elif suspicious:
                raise _GarbledError("reply body is neither a value nor an error", body)
        if not failed and any(b < 0x20 or b >= 0x7F for b in body):
            raise _GarbledError("non-printable byte in reply", body)
        return body, failed

    def _read_error_code(self) -> int | None:
        """Query ``EC`` after an error reply; ``None`` if it cannot be read."""
        try:
            return self.transact("EC", protocol.parse_int)
        except (DriveError, DriveTimeout, DriveProtocolError):
            return None


def check_baudrate(baud: object, name: str = "--baud") -> int:
    """``baud`` as an int in ``[MIN_BAUDRATE, MAX_BAUDRATE]``; raises
    :class:`~trunkrs.hardware.errors.ProfileError` (an input error) naming ``name`` otherwise."""
    from trunkrs.hardware.errors import ProfileError

    if isinstance(baud, bool) or not isinstance(baud, int):
        raise ProfileError(f"invalid value for `{name}`: {baud!r} (must be an integer)")
    if not MIN_BAUDRATE <= baud <= MAX_BAUDRATE:
        raise ProfileError(
            f"invalid value for `{name}`: {baud} (must be between {MIN_BAUDRATE} and "
            f"{MAX_BAUDRATE})"
        )
    return baud


def expect_empty(body: str) -> None:
    """Parser of assignment replies: the body must be empty."""
    if body:
        raise ValueError(f"unexpected reply body {body!r} to an assignment")


__all__ = [
    "AUTODETECT_BAUDRATES",
    "DEFAULT_BAUDRATE",
    "DriveConfig",
    "ElmoDrive",
    "check_baudrate",
    "expect_empty",
]
