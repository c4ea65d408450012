"""Fixtures for the drive tests: a drive emulator on a real pseudo-terminal, and drivers connected
to it through pyserial. Time-outs are generous (the machine may be loaded); no test asserts on
timing."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest
from trunkrs.hardware import ElmoDrive, load_motor
from trunkrs.hardware.emulator import DriveEmulator, EmulatorConfig

from hardware.child_process import SLOW_OK_DRIVE


@pytest.fixture
def make_emulator() -> Iterator[Callable[..., DriveEmulator]]:
    """Factory: ``make_emulator(**EmulatorConfig fields)`` -> a started emulator (stopped after)."""
    started: list[DriveEmulator] = []

    def make(**kwargs: object) -> DriveEmulator:
        emu = DriveEmulator(EmulatorConfig(**kwargs))  # type: ignore[arg-type]
        emu.start()
        started.append(emu)
        return emu

    yield make
    for emu in started:
        emu.stop()
        assert not emu.internal_errors, emu.internal_errors


@pytest.fixture(scope="session", autouse=True)
def no_leftover_threads() -> Iterator[None]:
    """After the whole run, no emulator or watchdog thread may still be alive."""
    yield
    names = ("drive-emulator", "drive-watchdog")
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        alive = [t.name for t in threading.enumerate() if t.name in names and t.is_alive()]
        if not alive:
            return
        time.sleep(0.05)
    raise AssertionError(f"threads left running: {alive}")


@pytest.fixture
def emulator(make_emulator: Callable[..., DriveEmulator]) -> DriveEmulator:
    """A started emulator with default settings (echo on, ``<code>?;`` errors)."""
    return make_emulator()


@pytest.fixture
def open_drive() -> Iterator[Callable[..., ElmoDrive]]:
    """Factory: ``open_drive(emulator, **kwargs of ElmoDrive.open)`` -> a synced driver."""
    opened: list[ElmoDrive] = []

    def make(emu: DriveEmulator, **kwargs: object) -> ElmoDrive:
        kwargs.setdefault("config", SLOW_OK_DRIVE)
        drive = ElmoDrive.open(emu.device, **kwargs)  # type: ignore[arg-type]
        opened.append(drive)
        return drive

    yield make
    for drive in opened:
        drive.close()


@pytest.fixture
def motor():
    """The bundled default motor."""
    return load_motor()
