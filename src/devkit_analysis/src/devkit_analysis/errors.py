"""The one error base of the bag analysis: the CLI catches it and prints one line."""
from __future__ import annotations


class AnalysisError(Exception):
    """Anything the analysis cannot do as asked; the message says what and where."""


class BagError(AnalysisError):
    """A bag that cannot be read at all; the message names the bag and why."""


class VehicleError(AnalysisError):
    """A vehicle constant that no vehicle has (zero, negative, NaN or infinite).

    Args:
        name: the constant's field name in :class:`devkit_analysis.analysis.Vehicle`.
        value: what it got.
    """

    def __init__(self, name: str, value: float):
        super().__init__(f"vehicle constant {name} = {value!r}: it must be a finite number > 0")
        self.name = name
        self.value = value


class UsageError(AnalysisError):
    """A command line that cannot be carried out (missing input, --out a file, ...)."""
