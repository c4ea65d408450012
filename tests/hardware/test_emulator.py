"""The emulator on its own: raw bytes through the pseudo-terminal, and the drive model with a
synthetic clock (deterministic physics, no waiting)."""

from __future__ import annotations

import serial
from trunkrs.hardware.emulator import DriveEmulator
from trunkrs.hardware.emulator_model import DriveModel
from trunkrs.hardware.plant import InertiaDampingPlant


def _raw(emu: DriveEmulator) -> serial.Serial:
    return serial.Serial(emu.device, 19200, timeout=2.0)


def _ask(port: serial.Serial, data: bytes) -> bytes:
    port.reset_input_buffer()
    port.write(data)
    return port.read_until(b";")


def test_echo_framing_and_error_codes_on_the_wire(emulator: DriveEmulator) -> None:
    with _raw(emulator) as port:
        assert _ask(port, b"EO\r") == b"EO\r1;"
        assert _ask(port, b"MO=1\r").endswith(b"?;")  # UM=5 at power-up: bad unit mode
        assert _ask(port, b"EC\r") == b"EC\r60;"
        assert _ask(port, b"MC=3\r") == b"MC=3\r\x02?;"  # read-only -> code 2
        assert _ask(port, b"PL[1]=50\r") == b"PL[1]=50\r\x15?;"  # > MC -> 21
        assert _ask(port, b"PL[7]\r") == b"PL[7]\r\x03?;"  # bad index -> 3
        assert _ask(port, b"XY\r") == b"XY\r\x02?;"  # unknown mnemonic -> 2
        port.write(b"UM=1;MO=1\r")  # ';' terminates too; each command gets its own reply
        assert port.read(12) == b"UM=1;" + b";" + b"MO=1\r" + b";"
        assert _ask(port, b"UM=2\r") == b"UM=2\r9?;"  # 57 = '9': motor must be off
        port.write(b"\r")  # bare terminator: echoed, no reply
        assert port.read(1) == b"\r"
        assert _ask(port, b"P\xc1X\r").endswith(b" ?;")  # byte >= 0x80 -> 32 (a space)
        assert _ask(port, b"EO=0\r") == b"EO=0\r;"  # the EO=0 line itself is still echoed
        port.reset_input_buffer()
        port.write(b"PX\r")
        assert port.read_until(b";") == b"0;"  # echo off now
    assert emulator.uart_errors == 1 and emulator.bare_terminators == 1


def test_manual_error_framing(make_emulator) -> None:
    emu = make_emulator(error_framing="manual", echo=False)
    with _raw(emu) as port:
        port.write(b"MC=3\r")
        assert port.read(3) == b"\x02;?"


def test_hang_and_mute_send_nothing(emulator: DriveEmulator) -> None:
    with serial.Serial(emulator.device, 19200, timeout=0.3) as port:
        emulator.inject("mute")
        port.write(b"MO=0\r")
        assert port.read(10) == b""
        assert emulator.commands()[-1] == "MO=0"  # executed anyway (broken TX line)
        emulator.clear_faults()
        emulator.inject("hang")
        port.write(b"VR\r")
        assert port.read(10) == b""
        assert emulator.commands()[-1] == "MO=0"  # not executed (dead drive)


def _model_on(pl1: float = 2.0, cl1: float = 1.0) -> DriveModel:
    m = DriveModel(plant=InertiaDampingPlant())
    for cmd in ("UM=1", f"PL[1]={pl1}", "PL[2]=1", f"CL[1]={cl1}", "MO=1"):
        assert m.execute(cmd, 0.0) == ("", None), cmd
    return m


def test_current_is_clamped_to_peak_then_continuous_limit() -> None:
    m = _model_on(pl1=2.0, cl1=1.0)
    assert m.execute("TC=5", 0.0) == ("", None)
    m.advance(0.05)
    assert abs(m.iq_a - 2.0) < 1e-6  # clamped to PL[1], first-order loop settled
    assert not m.current_limited
    m.advance(1.2)  # more than PL[2] = 1 s above CL[1]
    assert m.current_limited and abs(m.iq_a - 1.0) < 1e-3
    assert m.status_register() & (1 << 13)
    m.execute("TC=0.1", 1.2)
    m.advance(10.0)  # the average falls below 0.9 CL[1]: back to the peak limit
    assert not m.current_limited


def test_current_loop_is_first_order_and_zero_when_off() -> None:
    m = _model_on()
    m.execute("TC=1", 0.0)
    m.advance(0.001)  # one time constant
    assert 0.55 < m.iq_a < 0.7  # 1 - 1/e = 0.632 (substepped)
    m.execute("MO=0", 0.001)
    m.advance(0.002)
    assert m.iq_a == 0.0


def test_plant_turns_encoder_in_the_torque_direction() -> None:
    m = _model_on()
    m.execute("TC=0.3", 0.0)
    m.advance(0.2)
    assert m.position_counts() > 0 and m.velocity_counts_per_s() > 0
    body, _ = m.execute("PX", 0.2)
    assert int(body) == m.position_counts()
    assert m.execute("PX=0", 0.2) == (None, 57)  # only with the motor off


def test_model_faults() -> None:
    m = _model_on()
    m.inject_fault("peak-current")
    assert m.mo == 0 and m.mf == 0x8 and m.status_register() & (1 << 6)
    assert m.execute("MO=1", 0.0) == ("", None) and m.mf == 0  # MO=1 clears MF
    m.inject_fault("under-voltage")
    assert m.mf == 0x3000 and m.status_register() & 0xF == 3
    assert m.execute("MO=1", 0.0) == (None, 51)  # cannot start while the supply is low
    m.clear_faults()
    assert m.execute("MO=1", 0.0) == ("", None)


def test_model_input_errors() -> None:
    m = DriveModel()
    assert m.execute("TC=0.1", 0.0) == (None, 12)  # not in torque mode
    assert m.execute("UM=", 0.0) == (None, 18)
    assert m.execute("UM=1e3", 0.0) == (None, 162)
    assert m.execute("UM=" + "1" * 30, 0.0) == (None, 110)
    assert m.execute("(5+PX)", 0.0) == (None, 19)
    assert m.execute("CL[1]=11", 0.0) == (None, 21)  # > MC/2
    assert m.execute("IQ=1", 0.0) == (None, 23)
    assert m.execute("HX=1", 0.0) == ("", None) and m.execute("SR", 0.0)[0].startswith("0x")
