"""Errors and warnings of the FMI-Adapter.

Every message names what is wrong: the FMU file, the variable, the FMI
function and what the FMU itself logged.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable


def close_names(name: str, known: Iterable[str]) -> str:
    """The end of a message about an unknown `name`: "; did you mean A, B?"
    with up to three of the `known` names close to it, or nothing."""
    close = difflib.get_close_matches(name, list(known), n=3, cutoff=0.5)
    return f"; did you mean {', '.join(close)}?" if close else ""


class FMIAdapterError(Exception):
    """Base class of everything the FMI-Adapter raises."""


class FMUFileError(FMIAdapterError):
    """The FMU file is missing, not an FMU, or has no binary or interface we can run."""


class UnknownVariableError(FMIAdapterError, KeyError):
    """A variable name that the FMU does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class VariableUsageError(FMIAdapterError):
    """A variable used against its causality or type (a value on a non-input, say)."""


class AdapterStateError(FMIAdapterError):
    """A call that the adapter's current mode does not allow."""


class FMUCallError(FMIAdapterError):
    """An FMI function returned an error status; carries what the FMU logged.

    `instance` is the FMI instance name of the FMU that failed (a system's
    component is named by it). A failure of the FMU, not of a node's
    parameters: run_node leaves those on the master (keeps_parameters).
    """

    keeps_parameters = True

    def __init__(self, function: str, status: int, fmu_messages: list[str], fmu_path: str,
                 instance: str | None = None):
        label = {2: "discard", 3: "error", 4: "fatal"}.get(status, str(status))
        detail = "; ".join(fmu_messages) if fmu_messages else "the FMU logged nothing"
        super().__init__(f"{function} failed with status {label} in {fmu_path}: {detail}")
        self.function = function
        self.status = status
        self.fmu_messages = fmu_messages
        self.fmu_path = fmu_path
        self.instance = instance


class FMUErrorState(FMIAdapterError):
    """An FMU that failed while the node ran (a step, a set of its inputs): in
    its error state, which FMI allows only to reset or free; the node ends."""

    keeps_parameters = True


class StopTimeReached(FMIAdapterError):
    """A step past the FMU's stop time, when the adapter was asked to honour it."""


class SimulationTerminated(AdapterStateError):
    """The FMU asked to end the simulation: FMI 2.0's fmi2DoStep returned
    fmi2Discard with fmi2GetBooleanStatus(fmi2Terminated) true, FMI 3.0's
    fmi3DoStep said terminateSimulation (or, in model exchange, the event
    update or the integrator step did). The FMU was terminated there
    (fmi2Terminate/fmi3Terminate, as FMI asks of the importer) and steps no
    more; its values stay readable until close(). Every later step and
    sample is refused with this error. A call the adapter's state no longer
    allows, hence an AdapterStateError.

    Attributes:
        fmu_path: the FMU file.
        fmu_time: the FMU's time at its end (s), its last successful time.
        ros_time_ns: that time as ROS time in ns (None where it is unknown).
        instance: the FMI instance name.
        component: the component of a system whose FMU it is, or None.
    """

    def __init__(self, fmu_path: str, fmu_time: float, ros_time_ns: int | None = None,
                 instance: str | None = None, component: str | None = None):
        who = f"component {component!r} ({fmu_path})" if component else fmu_path
        ros = f" (ROS time {ros_time_ns * 1e-9:.3f} s)" if ros_time_ns is not None else ""
        super().__init__(f"{who} asked to end the simulation at t = {fmu_time:.9g} s{ros} and "
                         "was terminated there: it steps no more")
        self.fmu_path = fmu_path
        self.fmu_time = fmu_time
        self.ros_time_ns = ros_time_ns
        self.instance = instance
        self.component = component


class FMUValidationWarning(UserWarning):
    """The model description fails fmpy's strict schema validation but can run."""
