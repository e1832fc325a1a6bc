"""The joystick reader on a fake device that delivers real js_event records."""
from __future__ import annotations

import os

import pytest

from as_sim.joystick import (JS_EVENT_AXIS, JS_EVENT_BUTTON, JS_EVENT_INIT, JoystickError,
                             JoystickReader, JsEvent, TeleopMapping)


def fake_device(tmp_path, events):
    """A FIFO delivering `events`, like /dev/input/js0 does."""
    path = tmp_path / "js0"
    os.mkfifo(path)
    reader = JoystickReader(str(path))     # opened non-blocking before the writer
    writer = os.open(path, os.O_WRONLY)
    os.write(writer, b"".join(e.pack() for e in events))
    return reader, writer


def test_events_round_trip_the_kernel_layout():
    e = JsEvent(123456, -32767, JS_EVENT_AXIS, 1)
    assert len(e.pack()) == 8 and JsEvent.unpack(e.pack()) == e


def test_dead_man_button_and_axis_mapping(tmp_path):
    reader, writer = fake_device(tmp_path, [
        JsEvent(0, 0, JS_EVENT_BUTTON | JS_EVENT_INIT, 0),
        JsEvent(0, 0, JS_EVENT_AXIS | JS_EVENT_INIT, 1),
        JsEvent(10, -32767, JS_EVENT_AXIS, 1),       # stick fully forward
        JsEvent(12, 16384, JS_EVENT_AXIS, 0),        # half right
    ])
    try:
        mapping = TeleopMapping(enable_button=0, axis_linear=1, scale_linear=0.3,
                                axis_angular=0, scale_angular=0.5)
        assert reader.poll(1.0) == 4
        assert mapping.command(reader.state) is None          # dead-man released
        os.write(writer, JsEvent(20, 1, JS_EVENT_BUTTON, 0).pack())
        assert reader.poll(1.0) == 1
        v, w = mapping.command(reader.state)
        assert v == pytest.approx(0.3)
        assert w == pytest.approx(-0.5 * 16384 / 32767)        # right is CW
    finally:
        os.close(writer)
        reader.close()


def test_a_partial_record_waits_for_the_rest(tmp_path):
    reader, writer = fake_device(tmp_path, [])
    try:
        data = JsEvent(5, 1, JS_EVENT_BUTTON, 2).pack()
        os.write(writer, data[:5])
        assert reader.poll(0.2) == 0
        os.write(writer, data[5:])
        assert reader.poll(1.0) == 1 and reader.state.buttons[2] is True
    finally:
        os.close(writer)
        reader.close()


def test_missing_and_unplugged_devices_are_named(tmp_path):
    with pytest.raises(JoystickError, match="joystick /no/js9: No such file"):
        JoystickReader("/no/js9")
    reader, writer = fake_device(tmp_path, [JsEvent(0, 1, JS_EVENT_BUTTON, 0)])
    reader.poll(1.0)
    os.close(writer)                                         # the device goes away
    with pytest.raises(JoystickError, match="js0 was unplugged"):
        reader.poll(1.0)
    reader.close()
