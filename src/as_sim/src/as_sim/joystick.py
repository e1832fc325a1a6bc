"""A Linux joystick (/dev/input/js*) read directly, mapped to velocity
commands the way teleop_twist_joy does (Debian has no `joy` package).

js_event (linux/joystick.h): u32 time (ms), s16 value, u8 type, u8 number,
little-endian; type 0x01 button, 0x02 axis, | 0x80 for the initial state.
"""
from __future__ import annotations

import errno
import os
import select
import struct
from dataclasses import dataclass, field

EVENT = struct.Struct("<IhBB")
JS_EVENT_BUTTON, JS_EVENT_AXIS, JS_EVENT_INIT = 0x01, 0x02, 0x80
AXIS_MAX = 32767.0


class JoystickError(OSError):
    """The device is missing, unplugged or not a joystick; the message names it."""


@dataclass
class JsEvent:
    time_ms: int
    value: int
    type: int
    number: int

    @classmethod
    def unpack(cls, data: bytes) -> "JsEvent":
        return cls(*EVENT.unpack(data))

    def pack(self) -> bytes:
        return EVENT.pack(self.time_ms, self.value, self.type, self.number)


@dataclass
class JoystickState:
    """Axes normalised as ROS joy does: -value / 32767, so pushing the stick
    forward or left is positive."""

    axes: dict = field(default_factory=dict)
    buttons: dict = field(default_factory=dict)

    def apply(self, event: JsEvent) -> None:
        kind = event.type & ~JS_EVENT_INIT
        if kind == JS_EVENT_AXIS:
            self.axes[event.number] = -event.value / AXIS_MAX
        elif kind == JS_EVENT_BUTTON:
            self.buttons[event.number] = event.value != 0


class JoystickReader:
    """Reads js_event records from a device (or any file delivering them).

    Raises:
        JoystickError: on open, when the device is missing or unreadable;
            on poll, when it has been unplugged.
    """

    def __init__(self, device: str):
        self.device = device
        self.state = JoystickState()
        try:
            self.fd = os.open(device, os.O_RDONLY | os.O_NONBLOCK)
        except OSError as error:
            raise JoystickError(error.errno, f"joystick {device}: {error.strerror}") from None
        self._buffer = b""

    def poll(self, timeout: float = 0.0) -> int:
        """Apply every complete event available within `timeout` s; returns how many."""
        count = 0
        ready, _, _ = select.select([self.fd], [], [], timeout)
        while ready:
            try:
                chunk = os.read(self.fd, EVENT.size * 64)
            except BlockingIOError:
                break
            except OSError as error:
                if error.errno == errno.ENODEV:
                    raise JoystickError(error.errno, f"joystick {self.device} was unplugged") \
                        from None
                raise JoystickError(error.errno, f"joystick {self.device}: {error.strerror}") \
                    from None
            if not chunk:  # end of file: a device that went away (or a finished fake)
                raise JoystickError(errno.ENODEV, f"joystick {self.device} was unplugged")
            self._buffer += chunk
            while len(self._buffer) >= EVENT.size:
                self.state.apply(JsEvent.unpack(self._buffer[:EVENT.size]))
                self._buffer = self._buffer[EVENT.size:]
                count += 1
            ready, _, _ = select.select([self.fd], [], [], 0.0)
        return count

    def close(self) -> None:
        os.close(self.fd)


@dataclass
class TeleopMapping:
    """teleop_twist_joy's mapping: a dead-man button, one axis and scale each."""

    enable_button: int = 0
    axis_linear: int = 1
    scale_linear: float = 0.3
    axis_angular: int = 0
    scale_angular: float = 0.5

    def command(self, state: JoystickState) -> tuple[float, float] | None:
        """(v, w), or None while the dead-man button is released."""
        if not state.buttons.get(self.enable_button, False):
            return None
        return (self.scale_linear * state.axes.get(self.axis_linear, 0.0),
                self.scale_angular * state.axes.get(self.axis_angular, 0.0))
