"""What a MiL run gives: its one-line facts (:func:`summary`), its rows as CSV,
a profile as an FMI importer's input file, JSON, the Fig. 6/7/10-style plot;
each file written atomically (:func:`written_atomically`: an interrupted
write never leaves a partial file that looks complete)."""
from __future__ import annotations

import contextlib
import errno
import json
import os
import tempfile
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np

from as_core.motion import flip_times
from as_core.profiles import Profile
from as_sim.params import CASTERS

if TYPE_CHECKING:
    from .mil import MilRun


def summary(run: MilRun) -> dict:
    """The one-line facts of a run: did it turn, yaw reached, peak current, flips."""
    s = run.state
    h = run.params.h
    yaw_des = float(np.sum(run.des[:, 1]) * h)
    theta = float(s["theta"][-1])
    omega = s["omega"]
    moving = np.flatnonzero(np.abs(omega) > 0.05)
    # the turns the run commanded: a run cut short before its profile's turn
    # (--duration) has none, and did not "turn" by reaching 90 % of no yaw
    turn_segments = [seg for seg in run.profile.segments
                     if seg.w != 0.0 and seg.start < float(run.t[-1])]
    breakaway = None
    if turn_segments:
        seg = turn_segments[0]
        window = np.flatnonzero((run.t >= seg.start + run.extra.get("profile_start_s", 0.0))
                                & (np.abs(omega) > 0.05))
        breakaway = float(run.t[window[0]]) if window.size else None
    current = np.abs(s["I"])
    return {
        "scenario": run.profile.name, "mass_kg": run.params.m, "filter": run.filter,
        "seed": run.seed, "duration_s": round(float(run.t[-1]), 6),
        # turned: 90 % of the commanded yaw (None where none was commanded)
        "turned": bool(abs(theta) >= 0.9 * abs(yaw_des)) if turn_segments else None,
        "yaw_desired_rad": round(yaw_des, 4), "yaw_reached_rad": round(theta, 4),
        "yaw_ratio": round(theta / yaw_des, 4) if yaw_des else None,
        "breakaway_s": breakaway,
        "first_motion_s": float(run.t[moving[0]]) if moving.size else None,
        "peak_current_A": [round(float(current[:, 0].max()), 3),
                           round(float(current[:, 1].max()), 3)],
        "peak_torque_Nm": round(float(np.abs(s["T"]).max()), 3),
        "time_at_torque_limit_s": round(float(
            np.any(np.abs(s["T"]) >= run.params.T_max - 1e-6, axis=1).sum() * h), 6),
        "flip_times_s": dict(zip(CASTERS, flip_times(run.t, run.state["phi"]), strict=True)),
        "final_caster_angles_rad": [round(float(a), 4) for a in s["phi"][-1]],
        "real_time_factor": round(run.real_time_factor, 1),
        "schedule": run.extra.get("schedule", "mil"),
        "profile_start_s": run.extra.get("profile_start_s", 0.0),
        "filter_params": run.extra.get("filter_params", {}),
    }


CSV_COLUMNS = ["t", "v_des", "w_des", "v_cmd", "w_cmd", "v", "w", "theta", "T_L", "T_R", "I_L",
               "I_R", "phi_LF", "phi_RF", "phi_LB", "phi_RB", "mode_LF", "mode_RF", "mode_LB",
               "mode_RB", "T_bore_sum"]


def csv_rows(run: MilRun, every: float = 0.01) -> np.ndarray:
    """The run in CSV_COLUMNS order, one row per `every` seconds."""
    stride = max(1, round(every / run.params.h))
    idx = np.arange(stride - 1, len(run.t), stride)
    s = run.state[idx]
    return np.column_stack([
        run.t[idx], run.des[idx], run.cmd[idx], s["u"], s["omega"], s["theta"], s["T"], s["I"],
        s["phi"], s["mode"], s["T_bore"].sum(axis=1)])


@contextlib.contextmanager
def written_atomically(path: str) -> Iterator[str]:
    """A temporary path in `path`'s folder, renamed to `path` when the block
    ends without an error and removed otherwise: an interrupted write never
    leaves a partial file that looks complete. A symbolic link is written
    through (its target replaced, the link kept).

    Raises:
        OSError: `path` names something other than a regular file (a device
            such as /dev/full, a pipe): renaming onto it would replace it.
    """
    path = os.path.realpath(path)
    if os.path.exists(path) and not os.path.isfile(path):
        raise OSError(errno.EINVAL, "it is not a regular file; give a file name", path)
    folder, name = os.path.split(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".part", dir=folder)
    os.close(fd)
    try:
        yield tmp
        # mkstemp makes it private (0600); the file gets what open() would give it
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_csv(run: MilRun, path: str) -> None:
    """The run as CSV (CSV_COLUMNS, one row per 10 ms), written atomically."""
    rows = csv_rows(run)
    fmt = ["%.3f"] + ["%.9g"] * 15 + ["%d"] * 4 + ["%.9g"]
    with written_atomically(path) as tmp:
        np.savetxt(tmp, rows, delimiter=",", header=",".join(CSV_COLUMNS), comments="",
                   fmt=fmt)


INPUT_COLUMNS = ["time", "v_des", "w_des", "v_cmd", "w_cmd"]


def write_profile_csv(profile: Profile, path: str) -> None:
    """The command profile as an FMI importer's input file (``fmpy simulate
    --input-file``), written atomically: one row per knot (the importer
    interpolates linearly between them, as the profile is), the command under
    the names of the Path Filter's inputs and of the plant's, so that one file
    drives DevKitMiL.fmu and DevKitPlant.fmu alike."""
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(",".join(INPUT_COLUMNS) + "\n")
        for t in profile.knots():
            v, w = profile.command(t)
            f.write(f"{t!r},{v!r},{w!r},{v!r},{w!r}\n")


def write_json(data: Any, path: str) -> None:
    """`data` as indented JSON, written atomically."""
    with written_atomically(path) as tmp, open(tmp, "w", encoding="utf-8") as f:
        json.dump(data, f, indent=2)


def plot(run: MilRun, path: str) -> None:
    """The Fig. 6/7/10-style plot of the run, written atomically (format from the
    extension): desired vs simulated motion on top, casters and torques below."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    s = run.state
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    ax.plot(run.t, run.des[:, 0], "C0--", label="v desired")
    ax.plot(run.t, s["u"], "C0", label="v simulated")
    ax.plot(run.t, run.des[:, 1], "C1--", label="ω desired")
    ax.plot(run.t, s["omega"], "C1", label="ω simulated")
    if run.filter != "off":
        ax.plot(run.t, run.cmd[:, 0], "C0:", label="v filtered")
        ax.plot(run.t, run.cmd[:, 1], "C1:", label="ω filtered")
    ax.set_ylabel("m/s, rad/s")
    ax.legend(loc="upper right", fontsize=8, ncol=3)
    ax.set_title(f"{run.profile.name}, {run.params.m:g} kg, filter {run.filter}, "
                 f"seed {run.seed}")
    for i, name in enumerate(CASTERS):
        axes[1].plot(run.t, s["phi"][:, i], label=name)
    axes[1].set_ylabel("caster angle, rad")
    axes[1].legend(loc="upper right", fontsize=8, ncol=4)
    axes[2].plot(run.t, s["T"][:, 0], label="T left")
    axes[2].plot(run.t, s["T"][:, 1], label="T right")
    axes[2].set_ylabel("wheel torque, N m")
    axes[2].set_xlabel("t, s")
    axes[2].legend(loc="upper right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    try:
        with written_atomically(path) as tmp:
            fig.savefig(tmp, dpi=110, format=os.path.splitext(path)[1][1:] or "png")
    finally:
        plt.close(fig)
