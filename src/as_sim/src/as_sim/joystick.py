"""A Linux joystick (/dev/input/js*) read directly, mapped to velocity
commands the way teleop_twist_joy does (Debian has no `joy` package).

js_event (linux/joystick.h): u32 time (ms), s16 value, u8 type, u8 number,
little-endian; type 0x01 button, 0x02 axis, | 0x80 for the initial state.
"""
from __future__ import annotations

import errno
import fcntl
import os
import select
import stat
import struct
from collections.abc import Callable
from dataclasses import dataclass, field

from .errors import JoystickError

__all__ = [
    "JoystickError",
    "JoystickReader",
    "JoystickSettingError",
    "JoystickState",
    "JoystickTeleop",
    "JsEvent",
    "KeyboardTeleop",
    "TeleopMapping",
    "TeleopTick",
]

EVENT = struct.Struct("<IhBB")
JS_EVENT_BUTTON, JS_EVENT_AXIS, JS_EVENT_INIT = 0x01, 0x02, 0x80
AXIS_MAX = 32767.0


class JoystickSettingError(JoystickError):
    """An axis or button number the device does not have: a setting to fix, not a fault."""


# linux/joystick.h: _IOR('j', 0x11, __u8) and _IOR('j', 0x12, __u8)
JSIOCGAXES, JSIOCGBUTTONS = 0x80016A11, 0x80016A12


@dataclass
class JsEvent:
    """One kernel js_event record."""

    time_ms: int
    value: int
    type: int
    number: int

    @classmethod
    def unpack(cls, data: bytes) -> JsEvent:
        """The event in 8 bytes of the kernel's layout."""
        return cls(*EVENT.unpack(data))

    def pack(self) -> bytes:
        """The event in the kernel's layout (8 bytes)."""
        return EVENT.pack(self.time_ms, self.value, self.type, self.number)


@dataclass
class JoystickState:
    """Axes normalised as ROS joy does: -value / 32767, so pushing the stick
    forward or left is positive."""

    axes: dict = field(default_factory=dict)
    buttons: dict = field(default_factory=dict)

    def apply(self, event: JsEvent) -> None:
        """Update the axis or button the event names."""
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
        mode = os.fstat(self.fd).st_mode
        # a character device (a FIFO stands in for one in tests): a file or a
        # folder would read as garbage and then as "unplugged"
        if not (stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
            os.close(self.fd)
            self.fd = -1
            raise JoystickError(errno.ENODEV, f"joystick {device} is not a device (it is a "
                                              f"{'folder' if stat.S_ISDIR(mode) else 'file'})")
        self._buffer = b""
        # A character device that does not answer the joystick driver's ioctls
        # (/dev/zero, a tty) is no joystick: it would stream "events" for ever.
        if stat.S_ISCHR(mode) and self.counts() is None:
            self.close()
            raise JoystickError(errno.ENOTTY, f"joystick {device} is a character device but "
                                              "no joystick (it does not answer the joystick "
                                              "driver's JSIOCGAXES); give /dev/input/jsN")

    def counts(self) -> tuple[int, int] | None:
        """(axes, buttons) as the driver reports them; None for a device
        that does not answer the joystick ioctls (a FIFO in tests)."""
        try:
            axes = fcntl.ioctl(self.fd, JSIOCGAXES, b"\0")
            buttons = fcntl.ioctl(self.fd, JSIOCGBUTTONS, b"\0")
        except OSError:
            return None
        return axes[0], buttons[0]

    def poll(self, timeout: float = 0.0, most: int = 4096) -> int:
        """Apply the complete events available within `timeout` s, at most
        about `most` (a device that floods cannot hold the caller); returns
        how many."""
        count = 0
        ready, _, _ = select.select([self.fd], [], [], timeout)
        while ready and count < most:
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
        """Close the device (once; later calls do nothing)."""
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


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

    def check_device(self, device: str, counts: tuple[int, int] | None) -> None:
        """Refuse axis and button numbers the device does not have.

        Raises:
            JoystickSettingError: naming the setting, the number and the device's count.
        """
        if counts is None:
            return
        axes, buttons = counts
        for what, number, count in (("axis_linear", self.axis_linear, axes),
                                    ("axis_angular", self.axis_angular, axes),
                                    ("enable_button", self.enable_button, buttons)):
            if number >= count:
                noun = "buttons" if what == "enable_button" else "axes"
                raise JoystickSettingError(errno.EINVAL, f"~{what} = {number}: joystick {device} has "
                                                  f"{count} {noun} (0 to {count - 1})")


@dataclass
class TeleopTick:
    """What one tick of the teleop decided.

    Attributes:
        command: (v, w) to publish now, or None to publish nothing.
        error: a problem to report (the device is missing or went away), or None.
        info: a note to log once (the device was opened), or None.
    """

    command: tuple[float, float] | None
    error: str | None = None
    info: str | None = None


class JoystickTeleop:
    """The dead-man and unplug logic of the manual mode, ROS-free.

    Each tick reads the device (opening it again if it is missing or went
    away) and decides: the mapped command while the dead-man button is held,
    one zero when it is released, zero on every tick without a device (so a
    vehicle stops and stays stopped), nothing otherwise.

    Args:
        device: the joystick's path.
        mapping: axes, button and scales.
        open_reader: how to open a device (JoystickReader; tests inject).
    """

    def __init__(self, device: str, mapping: TeleopMapping,
                 open_reader: Callable[[str], JoystickReader] = JoystickReader):
        self.device, self.mapping, self._open = device, mapping, open_reader
        self.reader: JoystickReader | None = None
        self._enabled = False

    def tick(self, timeout: float = 0.0) -> TeleopTick:
        """One tick: read what the device has (waiting at most `timeout` s) and decide.

        Raises:
            JoystickSettingError: an axis or button the device does not have.
        """
        info = None
        try:
            if self.reader is None:
                self.reader = self._open(self.device)
                self.mapping.check_device(self.device, self.reader.counts())
                info = f"reading {self.device}"
            self.reader.poll(timeout)
        except JoystickSettingError:
            self.close()
            raise
        except JoystickError as error:
            self.close()
            self._enabled = False
            return TeleopTick((0.0, 0.0), f"{error}; stopping the vehicle")
        command = self.mapping.command(self.reader.state)
        released = command is None and self._enabled
        self._enabled = command is not None
        if released:
            return TeleopTick((0.0, 0.0), info=info)   # dead-man released: stop once
        return TeleopTick(command, info=info)

    def close(self) -> None:
        """Close the device, if open."""
        if self.reader is not None:
            self.reader.close()
            self.reader = None


class KeyboardTeleop:
    """The keyboard mode's keys, ROS-free: w/x faster/slower by `dv`, a/d
    left/right by `dw`, s or space stop, q quit."""

    HELP = "w/x: faster/slower, a/d: left/right, s or space: stop, q: quit"

    def __init__(self, dv: float = 0.05, dw: float = 0.1):
        self.dv, self.dw = dv, dw
        self.v = self.w = 0.0

    def key(self, key: str) -> bool:
        """Apply one key; False for quit."""
        if key == "q":
            return False
        self.v += {"w": self.dv, "x": -self.dv}.get(key, 0.0)
        self.w += {"a": self.dw, "d": -self.dw}.get(key, 0.0)
        if key in ("s", " "):
            self.v = self.w = 0.0
        return True
