"""Times as the adapter takes them (rospy.Time, rospy.Duration or seconds)
and the checks of a step size against what ROS time can represent.

ROS time counts whole nanoseconds. A step below 1 ns cannot be stamped at
all (``get_step_size`` would be zero and ``do_steps_until`` would never
end), and a step that is not a whole number of nanoseconds puts the FMU's
communication points between ROS stamps: both are refused here.
"""
from __future__ import annotations

import math
import numbers
from typing import Any

import rospy

from .errors import FMIAdapterError

TimeLike = rospy.Time | rospy.Duration | float | int

# ROS time has a resolution of 1 ns: a sample stamped within half of it of a
# grid point is at that point (k * step, and k * step after a round trip
# through nanoseconds, may differ in the last bit).
SAME_INSTANT = 0.5e-9
MIN_STEP = 1e-9          # s: ROS time's resolution
STEP_REL_TOLERANCE = 1e-6  # how far from whole nanoseconds a step may be


def nsec(t: Any) -> int:
    """Nanoseconds of a rospy/genpy Time or Duration, or of seconds.

    Raises:
        FMIAdapterError: not a time, or seconds that are NaN or infinite.
    """
    if t.__class__ is float or t.__class__ is int:  # the hot path: plain seconds
        if t - t != 0:  # NaN or infinite
            raise FMIAdapterError(f"time {t} is not finite")
        return int(round(t * 1e9))
    if hasattr(t, "to_nsec"):
        return int(t.to_nsec())
    if isinstance(t, numbers.Real) and not isinstance(t, bool):
        if not math.isfinite(t):
            raise FMIAdapterError(f"time {t} is not finite")
        return int(round(float(t) * 1e9))
    raise FMIAdapterError(f"{t!r} is not a time: give a rospy.Time, rospy.Duration or seconds")


def seconds(t: Any) -> float:
    """Seconds of a rospy/genpy Time or Duration, or of a number.

    Raises:
        TypeError: not a time (a string, None, a bool...).
    """
    if hasattr(t, "to_sec"):
        return float(t.to_sec())
    if isinstance(t, numbers.Real) and not isinstance(t, bool):
        return float(t)
    raise TypeError(f"expected rospy.Duration or seconds, got {t!r}")


def checked_step(step_size: Any, what: str, start_time: float = 0.0) -> float:
    """`step_size` in seconds if ROS time and the FMU's time can step by it.

    Args:
        step_size: the step (rospy.Duration or seconds).
        what: how to name it in a message ("step size", "the FMU's stepSize").
        start_time: the FMU time it steps from (a float must resolve the step there).

    Raises:
        FMIAdapterError: not a time, not finite and positive, below 1 ns, not
            a whole number of nanoseconds, or lost in the float resolution
            of the FMU's time.
    """
    try:
        step = seconds(step_size)
    except TypeError:
        raise FMIAdapterError(f"{what} {step_size!r} is not a time: give a rospy.Duration "
                              "or seconds") from None
    if not (math.isfinite(step) and step > 0.0):
        raise FMIAdapterError(f"{what} {step_size!r} is invalid: it must be a finite time > 0 s")
    if step < MIN_STEP:
        raise FMIAdapterError(f"{what} {step:g} s is below 1 ns, the resolution of ROS time: "
                              "ROS cannot stamp such steps (the smallest is 1e-09 s)")
    whole_ns = round(step * 1e9)
    if abs(whole_ns * 1e-9 - step) > STEP_REL_TOLERANCE * step:
        raise FMIAdapterError(f"{what} {step:.12g} s is not a whole number of nanoseconds, "
                              f"so ROS time (1 ns) cannot represent it; the nearest is "
                              f"{whole_ns * 1e-9:.9g} s")
    if abs((start_time + step) - start_time - step) > STEP_REL_TOLERANCE * step:
        raise FMIAdapterError(f"{what} {step:g} s is lost in the float resolution of the "
                              f"FMU's time at its start time {start_time:g} s")
    return step
