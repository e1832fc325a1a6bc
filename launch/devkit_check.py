"""The DevKit launch's own argument checks, run by devkit.launch while it loads.

roslaunch has no way to refuse an argument with a message of its own, but it
runs a ``<param command=...>`` while it reads the file, before it starts a
master or a node. devkit.launch calls this script that way: a bad argument
is one line on stderr naming it, what it got and what is allowed, and exit
status 1, which makes roslaunch refuse the launch before anything drives.

Checked here: the arguments only the launch interprets (``path_filter``,
``record``, ``input``, ``sim_speed``, ``plant``), ``bag_dir`` (created if missing, so
that rosbag never fails after the profile has started), and ``mass`` and
``profile`` through the very functions the nodes use (``as_sim`` plant
parameters, ``as_core`` scenarios), so that no rule is written twice; so are
the vehicle model's switches ``compliance`` and ``load_transfer`` (0 or 1),
``plant_step`` (a number of seconds > 0, with ``plant:=fmu`` only) and
``plant_params`` (a YAML mapping of names to scalars).
``input:=keyboard`` needs xterm, which the launch runs manual_input in.
``seed`` and ``real_time_factor`` are the engine simulator's own parameters:
its parameter checks refuse them, and the launch ends because the node is
required.

On success it prints a one-line summary of the run, the value of the
``/devkit/run`` parameter.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import sys

CHOICES = {
    "input": ("profile", "joystick", "keyboard"),
    "sim_speed": ("fast", "realtime"),
    "path_filter": ("true", "false", "feedback"),
    "record": ("true", "false"),
    "plant": ("sim", "fmu"),
}


class LaunchArgError(ValueError):
    """A launch argument roslaunch would pass on unchecked.

    Args:
        name: the argument (``mass``).
        got: its value as given.
        allowed: what is allowed, in words.
    """

    def __init__(self, name: str, got: str, allowed: str):
        super().__init__(f"{name}:={got} is invalid: {allowed}")


def check_choice(name: str, value: str) -> str:
    """`value` of the launch argument `name`, if among its choices.

    Raises:
        LaunchArgError: naming the argument and the choices.
    """
    word = value.strip().lower() if name in ("path_filter", "record") else value.strip()
    if word not in CHOICES[name]:
        raise LaunchArgError(name, value, "it must be one of " + ", ".join(CHOICES[name]))
    return word


def check_mass(value: str) -> float:
    """The mass in kg, judged by the plant's own parameter rules.

    Raises:
        LaunchArgError: naming ``mass`` and the plant's objection.
    """
    from as_sim.params import ParameterError, PlantParams
    try:
        return PlantParams().with_overrides(m=value).m
    except ParameterError as error:
        raise LaunchArgError("mass", value, str(error)) from None


def check_model_switch(name: str, value: str) -> int:
    """A vehicle-model switch (``compliance``, ``load_transfer``: 0 or 1),
    judged by the plant's own parameter rules.

    Raises:
        LaunchArgError: naming the argument and the plant's objection.
    """
    from as_sim.params import ParameterError, PlantParams
    try:
        return getattr(PlantParams().with_overrides(**{name: value}), name)
    except ParameterError as error:
        raise LaunchArgError(name, value, str(error)) from None


def check_profile(value: str) -> str:
    """The profile's name, if manual_input_node can play it.

    Raises:
        LaunchArgError: naming ``profile`` and the known scenarios.
    """
    from as_core.profiles import ProfileError, scenario
    try:
        scenario(value)
    except ProfileError as error:
        raise LaunchArgError("profile", value, str(error)) from None
    return value


def check_plant_step(value: str, plant: str) -> float | None:
    """The plant FMU's communication step in s, None when not given.

    Whether it is a whole multiple of the system's master step and of the
    plant's internal step ``h`` the node's system checks say (a FATAL line
    naming ``step_size``); this check keeps the words and values that reached
    roslaunch's ``type="double"`` or the node unnamed.

    Raises:
        LaunchArgError: not a number of seconds > 0, or given for ``plant:=sim``.
    """
    if not value.strip():
        return None
    try:
        step = float(value)
    except ValueError:
        step = math.nan
    if not math.isfinite(step) or step <= 0.0:
        raise LaunchArgError("plant_step", value, "it must be a number of seconds > 0, a whole "
                             "multiple of 1 ms (or empty: 1 ms)")
    if plant != "fmu":
        raise LaunchArgError("plant_step", value, "it is the plant FMU's step, for plant:=fmu "
                             "(engine_sim_node steps the plant by its h)")
    return step


def check_plant_params(path: str) -> dict | None:
    """The plant parameters of the rosparam YAML `path`, None when not given.

    Their names and values each plant judges itself (engine_sim_node's
    parameter checks, the FMU at its initialisation); this check refuses what
    would reach neither: roslaunch loads a list into the FMU's parameter
    namespace and the launch's own ``m`` replaces it, so the run went on with
    the defaults.

    Raises:
        LaunchArgError: no such file, not YAML, or not a mapping of names to
            scalars.
    """
    if not path.strip():
        return None
    import yaml
    try:
        with open(os.path.expanduser(path), encoding="utf-8") as f:
            data = yaml.safe_load(f)
    except OSError as error:
        raise LaunchArgError("plant_params", path, f"it cannot be read ({error.strerror})") \
            from None
    except yaml.YAMLError as error:
        raise LaunchArgError("plant_params", path, f"it is not valid YAML ({error})") from None
    allowed = "it must be a mapping of plant parameter names to numbers (sigma_rel: 0.0)"
    if not isinstance(data, dict):
        raise LaunchArgError("plant_params", path, f"{allowed}, not {type(data).__name__}")
    for name, value in data.items():
        if isinstance(value, (dict, list)):
            raise LaunchArgError("plant_params", path, f"{allowed}; {name!r} is a "
                                 f"{type(value).__name__}")
    return data


def prepare_bag_dir(path: str) -> str:
    """`path` as an existing, writable folder (created when missing), named so
    that rosbag record takes it as this check does.

    Raises:
        LaunchArgError: it is empty, relative or begins with ~ (rosbag, in
            the launch's record node, runs in ROS_HOME and expands no ~: its
            bags would go elsewhere than the folder checked here), holds a
            ' (the record node's quoting of the path), is a file, or cannot
            be created or written.
    """
    if not path.strip():
        raise LaunchArgError("bag_dir", path, "it must name a folder")
    if path.startswith("~") or not os.path.isabs(path):
        raise LaunchArgError("bag_dir", path, "it must be an absolute path (rosbag record runs "
                             "in ROS_HOME, ~/.ros, and expands no ~: a relative path or one "
                             "with ~ would put the bags elsewhere); give /home/you/bags, or "
                             "$(env HOME)/bags in a launch file")
    if "'" in path:
        raise LaunchArgError("bag_dir", path, "it must not hold a ' (the launch quotes the "
                             "path with it for rosbag record)")
    full = os.path.abspath(path)
    if os.path.exists(full) and not os.path.isdir(full):
        raise LaunchArgError("bag_dir", path, f"{full} exists and is not a folder")
    try:
        os.makedirs(full, exist_ok=True)
    except OSError as error:
        raise LaunchArgError("bag_dir", path,
                             f"the folder cannot be created ({error.strerror})") from None
    if not os.access(full, os.W_OK | os.X_OK):
        raise LaunchArgError("bag_dir", path, f"{full} is not writable")
    return full


def check_patience(value: str) -> float:
    """The lockstep clock's patience: wall seconds in (0, 3600].

    Raises:
        LaunchArgError: anything else, named.
    """
    allowed = "give the wall seconds the clock waits for a node's part of a tick, in (0, 3600]"
    try:
        seconds = float(value)
    except ValueError:
        raise LaunchArgError("patience", value, allowed) from None
    if not (math.isfinite(seconds) and 0.0 < seconds <= 3600.0):
        raise LaunchArgError("patience", value, allowed)
    return seconds


def check(args: argparse.Namespace) -> str:
    """All checks of the launch's arguments; the run's summary line.

    Raises:
        LaunchArgError: the first invalid argument.
    """
    path_filter = check_choice("path_filter", args.path_filter)
    record = check_choice("record", args.record) == "true"
    mode = check_choice("input", args.input)
    speed = check_choice("sim_speed", args.sim_speed)
    plant = check_choice("plant", args.plant)
    mass = check_mass(args.mass)
    check_plant_step(args.plant_step, plant)
    check_plant_params(args.plant_params)
    check_patience(args.patience)
    model = [name.replace("_", " ") for name in ("compliance", "load_transfer")
             if check_model_switch(name, getattr(args, name))]
    if mode == "keyboard" and shutil.which("xterm") is None:
        # the launch runs manual_input in an xterm (launch-prefix) for its keys
        raise LaunchArgError("input", args.input, "keyboard mode runs manual_input in an "
                             "xterm, and xterm is not installed (apt-get install xterm)")
    what = check_profile(args.profile) if mode == "profile" else mode
    words = {"true": "on", "false": "off", "feedback": "feedback"}[path_filter]
    summary = (f"{what} at {mass:g} kg{''.join(', ' + m for m in model)}, Path Filter "
               f"{words}, sim_speed {speed}" + (", filter and plant as FMUs" if plant == "fmu" else ""))
    if record:
        summary += f", bags in {prepare_bag_dir(args.bag_dir)}"
    return summary


EMPTY_ARG = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):=\s*$")


def empty_launch_args(argv: list[str]) -> list[str]:
    """The names of the launch arguments `argv` gives empty (``bag_dir:=``):
    roslaunch drops them without a word (rosgraph.names.load_mappings keeps
    only names with a value) and runs with their defaults."""
    return [m.group(1) for arg in argv if (m := EMPTY_ARG.match(arg))]


def launching_command_line() -> list[str]:
    """The arguments of the roslaunch (or scripts/run_launch.py) that runs
    this check: the nearest ancestor process whose command line names a
    .launch file ([] when none is found, as when called by hand)."""
    pid = os.getppid()
    for _ in range(4):  # roslaunch, or setsid and a shell on the way
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
            with open(f"/proc/{pid}/stat", "rb") as f:
                parent = int(f.read().rsplit(b")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            return []
        if any(a.endswith(".launch") for a in argv):
            return argv
        pid = parent
    return []


def check_no_empty_args(argv: list[str]) -> None:
    """Refuse a launch argument given empty on the command line.

    Raises:
        LaunchArgError: naming it.
    """
    for name in empty_launch_args(argv):
        raise LaunchArgError(name, "", "an empty value is dropped by roslaunch, which would "
                             "run with the argument's default instead; give a value, or leave "
                             "the argument out for its default")


def main(argv: list[str] | None = None) -> int:
    """Check the arguments given as ``--name value``; 0 if all are valid."""
    parser = argparse.ArgumentParser(prog="devkit.launch")
    for name in ("path_filter", "record", "mass", "input", "profile", "sim_speed", "bag_dir"):
        parser.add_argument("--" + name, required=True)
    parser.add_argument("--plant", default="sim")
    parser.add_argument("--plant_step", default="")
    parser.add_argument("--plant_params", default="")
    parser.add_argument("--patience", default="10")
    for name in ("compliance", "load_transfer"):   # the vehicle model's switches: rigid
        parser.add_argument("--" + name, default="0")
    try:
        check_no_empty_args(launching_command_line())
        summary = check(parser.parse_args(argv))
    except LaunchArgError as error:
        print(f"[FATAL] devkit.launch: {error}", file=sys.stderr, flush=True)
        return 1
    print(summary)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:  # Ctrl-C while the launch loads: roslaunch is stopping it
        sys.exit(130)
    except BrokenPipeError:
        # roslaunch, interrupted while it loads, no longer reads our line; the
        # interpreter's own last flush would fail again, so stdout goes nowhere
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(130)
