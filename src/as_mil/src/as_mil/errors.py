"""The errors of the calibration: one base, so that the command catches every
refusal with one clause and prints its one line."""
from __future__ import annotations


class CalibrationError(Exception):
    """Anything the calibration cannot do as asked; the message names the bag,
    the topic, the parameter or the option."""


class UsageError(CalibrationError):
    """A command line that cannot be carried out: an unknown parameter, a bad
    value, a mass the bags contradict (exit status 2)."""


class BagUnusable(CalibrationError):
    """A bag that gives the fit nothing: unreadable, without the commands or
    the engine data, or without one whole segment. The others go on."""
