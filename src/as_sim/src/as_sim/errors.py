"""The one error base of as_sim, so that a caller (the nodes, as_mil's
commands) catches every refusal of the package with one clause.

Node parameters read through ``node_kit.params`` raise that package's
``ParameterError``; everything as_sim itself refuses derives from
:class:`AsSimError`.
"""
from __future__ import annotations


class AsSimError(Exception):
    """Base of every error as_sim raises; the message names what was refused."""


class PlantParameterError(AsSimError, ValueError):
    """An unknown plant parameter or a value outside its physical range;
    the message names the parameter, the value and the allowed range."""


class SettingError(AsSimError, ValueError):
    """A setting of the simulator core (a timeout, a rate, a seed) out of range."""


class PlantError(AsSimError, RuntimeError):
    """The compiled model is missing or refuses its input or state."""


class CommandError(AsSimError, ValueError):
    """A velocity command the simulator refuses (NaN or infinite)."""


class JoystickError(AsSimError, OSError):
    """The joystick device is missing, unplugged or not a joystick; the message names it.

    Args:
        errno: the OS error number; strerror: the message (naming the device).
    """

    def __str__(self) -> str:
        return self.strerror or super().__str__()  # without OSError's "[Errno n]" prefix
