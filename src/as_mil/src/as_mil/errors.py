"""The errors of as_mil's experiments.

The MiL runs and the study refuse with :class:`MilError` and
:class:`StudyError`, which are as_sim's :class:`~as_sim.errors.AsSimError`
too: a command catches the vehicle's refusals (a plant parameter out of
range) and the experiment's with one clause and prints its one line. The
calibration has its own base, :class:`CalibrationError`.
"""
from __future__ import annotations

from as_sim.errors import AsSimError


class MilError(AsSimError, ValueError):
    """A model-in-the-loop run that cannot be made as asked (unknown filter,
    missing FMU, a duration too long to record)."""


class StudyError(AsSimError, ValueError):
    """A tuning study that cannot go on as asked (a bad grid or list, a
    study table of another study, an unreachable or lost Dask cluster); the
    message names the option, file or address and what is allowed."""


class CalibrationError(Exception):
    """Anything the calibration cannot do as asked; the message names the bag,
    the topic, the parameter or the option."""


class UsageError(CalibrationError):
    """A command line that cannot be carried out: an unknown parameter, a bad
    value, a mass the bags contradict (exit status 2)."""


class BagUnusable(CalibrationError):
    """A bag that gives the fit nothing: unreadable, without the commands or
    the engine data, or without one whole segment. The others go on."""
