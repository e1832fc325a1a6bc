"""The joystick reader on a fake device that delivers real js_event records."""
from __future__ import annotations

import os

import pytest

from as_sim.joystick import (
    EVENT,
    JS_EVENT_AXIS,
    JS_EVENT_BUTTON,
    JS_EVENT_INIT,
    JoystickError,
    JoystickReader,
    JoystickSettingError,
    JoystickState,
    JoystickTeleop,
    JsEvent,
    KeyboardTeleop,
    TeleopMapping,
)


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


# ------------------------------------------------------------ the teleop logic, no master

def test_teleop_dead_man_stop_once_and_unplugging(tmp_path):
    path = tmp_path / "js0"
    os.mkfifo(path)
    teleop = JoystickTeleop(str(path), TeleopMapping(0, 1, 0.3, 0, 0.5))
    first = teleop.tick()                                  # opens the device, nothing yet
    assert first.info == f"reading {path}" and first.command is None and first.error is None
    writer = os.open(path, os.O_WRONLY)
    try:
        os.write(writer, JsEvent(1, -32767, JS_EVENT_AXIS, 1).pack())
        assert teleop.tick(1.0).command is None            # stick forward, button released
        os.write(writer, JsEvent(2, 1, JS_EVENT_BUTTON, 0).pack())
        assert teleop.tick(1.0).command == pytest.approx((0.3, 0.0))
        os.write(writer, JsEvent(3, 0, JS_EVENT_BUTTON, 0).pack())
        assert teleop.tick(1.0).command == (0.0, 0.0)      # released: one stop ...
        assert teleop.tick(0.0).command is None            # ... and then silence
        os.write(writer, JsEvent(4, 1, JS_EVENT_BUTTON, 0).pack())
        assert teleop.tick(1.0).command == pytest.approx((0.3, 0.0))
    finally:
        os.close(writer)                                   # unplugged while held
    gone = teleop.tick(1.0)
    assert gone.command == (0.0, 0.0)
    assert gone.error == f"joystick {path} was unplugged; stopping the vehicle"
    assert teleop.reader is None


def test_teleop_without_a_device_stops_on_every_tick():
    teleop = JoystickTeleop("/no/js9", TeleopMapping())
    for _ in range(3):
        tick = teleop.tick()
        assert tick.command == (0.0, 0.0)
        assert tick.error == "joystick /no/js9: No such file or directory; stopping the vehicle"


class FakeReader:
    """A device that says it has 2 axes and 4 buttons."""

    def __init__(self, device):
        self.state = JoystickState()

    def counts(self):
        return 2, 4

    def poll(self, timeout=0.0):
        return 0

    def close(self):
        pass


@pytest.mark.parametrize("mapping, words", [
    (TeleopMapping(axis_linear=2), "~axis_linear = 2: joystick js has 2 axes"),
    (TeleopMapping(axis_angular=5), "~axis_angular = 5: joystick js has 2 axes"),
    (TeleopMapping(enable_button=4), r"~enable_button = 4: joystick js has 4 buttons \(0 to 3\)"),
])
def test_axes_and_buttons_the_device_lacks_are_named(mapping, words):
    teleop = JoystickTeleop("js", mapping, open_reader=FakeReader)
    with pytest.raises(JoystickSettingError, match=words):
        teleop.tick()
    assert JoystickTeleop("js", TeleopMapping(), open_reader=FakeReader).tick().command is None


def test_keyboard_keys():
    keys = KeyboardTeleop(dv=0.05, dw=0.1)
    for key in "wwad":
        assert keys.key(key)
    assert (keys.v, keys.w) == pytest.approx((0.1, 0.0))
    keys.key("x")
    keys.key("a")
    assert (keys.v, keys.w) == pytest.approx((0.05, 0.1))
    keys.key(" ")
    assert (keys.v, keys.w) == (0.0, 0.0)
    assert keys.key("q") is False


@pytest.mark.parametrize("kind", ["file", "folder"])
def test_a_file_or_folder_is_not_a_joystick(tmp_path, kind):
    path = tmp_path / "js0"
    if kind == "file":
        path.write_bytes(b"not a joystick")
    else:
        path.mkdir()
    with pytest.raises(JoystickError, match=f"joystick {path} is not a device \\(it is a {kind}\\)"):
        JoystickReader(str(path))


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null"])
def test_a_character_device_that_is_no_joystick_is_refused(device):
    # /dev/zero streamed zero "events" without end: 100 % CPU, nothing published
    with pytest.raises(JoystickError, match=f"joystick {device} is a character device but no "
                                            "joystick"):
        JoystickReader(device)


def test_a_flooding_device_cannot_hold_a_poll(tmp_path):
    fifo = tmp_path / "js"
    os.mkfifo(fifo)
    reader = JoystickReader(str(fifo))
    writer = os.open(fifo, os.O_WRONLY)
    try:
        os.write(writer, EVENT.pack(0, 0, 1, 0) * 3000)   # more than one poll takes
        first = reader.poll(most=1000)
        assert 1000 <= first < 3000
        assert first + reader.poll() == 3000
    finally:
        os.close(writer)
        reader.close()
