"""One reader of private ROS parameters for every node of the stack.

A node declares its parameters as :class:`Param` specs (type, default,
unit, allowed range or choices) and reads them all with :func:`read_params`.
A value of the wrong type or out of range raises :class:`ParameterError`
naming the parameter, what it got and what is allowed; the node's ``main``
turns that into one FATAL line and exit status 1 (:func:`run_node`).
Private parameters the node does not know are reported with the close
names (:func:`warn_unknown`): a typo like ``_dd:=1`` must not pass silently.

The checking itself (:func:`check_value`, :func:`unknown_names`) is plain
Python, tested without a master; only :func:`read_params`,
:func:`warn_unknown` and :func:`run_node` talk to rospy.
"""
from __future__ import annotations

import difflib
import math
import re
import urllib.parse
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from .ros_time import shutting_down


class ParameterError(ValueError):
    """A node parameter of the wrong type or out of its range.

    Args:
        name: the parameter's resolved name (``/node/rate``).
        got: the value found.
        allowed: what is allowed, in words (``a number > 0 Hz``).
    """

    def __init__(self, name: str, got: Any, allowed: str):
        super().__init__(f"parameter {name} = {got!r} is invalid: it must be {allowed}")
        self.name = name
        self.got = got
        self.allowed = allowed


_KIND_WORD = {float: "a number", int: "an integer", bool: "true or false", str: "a string"}


@dataclass(frozen=True)
class Param:
    """The spec of one private parameter.

    Args:
        name: the name without ``~``.
        default: its value when not set; None makes it optional (read as None).
        kind: float, int, bool or str.
        unit: its unit, for messages ("s", "Hz", "kg"; "" for none).
        low, high: bounds, or None; ``low_open``/``high_open`` make them strict.
        choices: for str (or int) parameters, the allowed values.
        doc: what it is, in a few words (for ``--help``-like listings).
    """

    name: str
    default: Any
    kind: type = float
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple | None = None
    doc: str = ""

    def allowed(self) -> str:
        """What the parameter accepts, in words."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        words = [_KIND_WORD[self.kind]]
        unit = f" {self.unit}" if self.unit else ""
        low, high = _bound(self.low), _bound(self.high)
        if self.low is not None and self.high is not None:
            words.append(f"in {'(' if self.low_open else '['}{low}, {high}"
                         f"{')' if self.high_open else ']'}{unit}")
        elif self.low is not None:
            words.append(f"{'>' if self.low_open else '>='} {low}{unit}")
        elif self.high is not None:
            words.append(f"{'<' if self.high_open else '<='} {high}{unit}")
        elif unit:
            words.append(f"(in{unit})")
        return " ".join(words)


def _bound(x: float | None) -> str:
    # an integer bound in full (2147483647, not 2.14748e+09)
    return str(x) if isinstance(x, int) else f"{x:g}" if x is not None else ""


def from_text(value: Any) -> Any:
    """A number given as text, as that number; anything else as it is.

    rosparam, ``_name:=value`` and a launch file's ``<param>`` read YAML 1.1,
    where ``1e6`` and ``-2E-3`` (an exponent without a dot) are strings, not
    numbers: every reader of a number from a ROS parameter takes them so
    (check_value, FMIAdapter.initialize_from_ros_parameters, a ~system's
    parameters). Text that is no number stays text, for the caller to refuse.
    """
    if isinstance(value, str):
        text = value.strip()
        for kind in (int, float):
            try:
                return kind(text)
            except ValueError:
                continue
    return value


def check_value(spec: Param, value: Any, resolved_name: str | None = None) -> Any:
    """`value` converted to `spec`'s kind, or ParameterError.

    Numbers are accepted for float (and numeric text such as "1e-5", which
    YAML 1.1 reads as a string); a float with an integer value for int;
    only real booleans (or "true"/"false") for bool; NaN and infinities
    never (a timeout of inf is spelled as a large number on purpose).

    Raises:
        ParameterError: naming the parameter, the value and what is allowed.
    """
    name = resolved_name or "~" + spec.name
    fail = ParameterError(name, value, spec.allowed())
    if spec.kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
        raise fail
    if spec.kind is str:
        if not isinstance(value, str):
            raise fail
        converted: Any = value
    elif spec.kind is int:
        value = from_text(value)
        if isinstance(value, bool):
            raise fail
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, int):
            raise fail
        converted = value
    elif spec.kind is float:
        value = from_text(value)  # rosparam reads YAML 1.1, where `1e-5` (no dot) is a string
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail
        converted = float(value)
        if not math.isfinite(converted):
            raise fail
    else:  # pragma: no cover - a spec error, not a user's
        raise TypeError(f"Param {spec.name}: unsupported kind {spec.kind!r}")
    if spec.choices is not None and converted not in spec.choices:
        raise fail
    if spec.low is not None and (converted < spec.low or (spec.low_open and converted == spec.low)):
        raise fail
    if spec.high is not None and (converted > spec.high
                                  or (spec.high_open and converted == spec.high)):
        raise fail
    return converted


def check_params(specs: Sequence[Param], given: Mapping[str, Any],
                 prefix: str = "~") -> dict[str, Any]:
    """Every spec's value from `given` (by name) or its default, checked.

    Raises:
        ParameterError: the first invalid one.
    """
    values = {}
    for spec in specs:
        if spec.name in given:
            values[spec.name] = check_value(spec, given[spec.name], prefix + spec.name)
        else:
            values[spec.name] = spec.default
    return values


def unknown_names(given: Iterable[str], known: Iterable[str]) -> dict[str, list[str]]:
    """The names of `given` not in `known`, each with up to three close known names."""
    known = list(known)
    return {name: difflib.get_close_matches(name, known, n=3, cutoff=0.6)
            for name in given if name not in known}


# ------------------------------------------------------------------ rospy side
def _private_names() -> dict[str, str]:
    """The node's private parameters: {name relative to ~: resolved name}."""
    import rospy
    prefix = rospy.get_name().rstrip("/") + "/"
    names = {}
    for full in rospy.get_param_names():
        if full.startswith(prefix):
            names[full[len(prefix):]] = full
    return names


def read_params(specs: Sequence[Param]) -> dict[str, Any]:
    """The node's private parameters of `specs`, checked (defaults where unset).

    A value given as text of another kind (``_w_max:=1e2``, which rosparam's
    YAML 1.1 reads as the string "1e2"; ``"true"``) is written back as the
    number (bool) it was read as, so that whatever reads the parameter server
    after this (dynamic_reconfigure's Server, which compares it with its
    bounds; ``rosparam get``) finds the value the node uses.

    Raises:
        ParameterError: the first invalid one, by its resolved name.
    """
    import rospy
    given = {}
    for spec in specs:
        key = "~" + spec.name
        if rospy.has_param(key):
            given[spec.name] = rospy.get_param(key)
    values = check_params(specs, given, prefix=rospy.get_name().rstrip("/") + "/")
    for name, raw in given.items():
        if type(raw) is not type(values[name]):
            rospy.set_param("~" + name, values[name])
    return values


def warn_unknown(known: Iterable[str], ignore: Callable[[str], bool] | None = None) -> list[str]:
    """Warn once about each private parameter not in `known`, with close names.

    Nested names (``a/b``) are judged by their first part. `ignore` lets a
    node accept families of names (an FMU's variables, say).

    Returns:
        The unknown names, as warned.
    """
    import rospy
    known = set(known)
    given = {name.split("/")[0] for name in _private_names()}
    given = {name for name in given if not (ignore and ignore(name))}
    unknown = unknown_names(sorted(given), sorted(known))
    for name, close in unknown.items():
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        rospy.logwarn("%s: unknown parameter ~%s is ignored%s", rospy.get_name(), name, hint)
    return list(unknown)


XMLRPC_INT = (-2**31, 2**31 - 1)  # the integers a ROS parameter can hold (XML-RPC i4)


def oversized_int_params(argv: Sequence[str]) -> str | None:
    """The message for the first ``_name:=value`` argument whose value YAML
    reads as an integer that no ROS parameter can hold, or None."""
    import yaml
    for arg in argv:
        if not arg.startswith("_") or ":=" not in arg:
            continue
        key, _, text = arg.partition(":=")
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            continue
        if isinstance(value, int) and not isinstance(value, bool) \
                and not XMLRPC_INT[0] <= value <= XMLRPC_INT[1]:
            return (f"parameter ~{key[1:]} = {text} is invalid: a ROS parameter holds integers "
                    f"in [{XMLRPC_INT[0]}, {XMLRPC_INT[1]}] (XML-RPC)")
    return None


def master_uri_problem(uri: str) -> str | None:
    """What makes `uri` (ROS_MASTER_URI, or __master:=) no master's address,
    or None: rospy would die on it in a traceback, or hang.

    Args:
        uri: the master's URI as the node got it.
    """
    allowed = "it must be http://HOST:PORT (as http://localhost:11311)"
    try:
        parts = urllib.parse.urlsplit(uri)
        port = parts.port
    except ValueError as error:  # a bad IPv6 host, a port not a number or > 65535
        return f"ROS_MASTER_URI {uri!r} is no master's address ({error}): {allowed}"
    if parts.scheme not in ("http", "https") or not parts.hostname:
        return f"ROS_MASTER_URI {uri!r} is no master's address: {allowed}"
    if port == 0:
        return f"ROS_MASTER_URI {uri!r} is no master's address (port 0): {allowed}"
    return None


def run_node(name: str, build: Callable[[], Any], run: Callable[[Any], Any],
             errors: tuple[type[BaseException], ...] = (), close: Callable[[Any], Any] | None = None,
             anonymous: bool = False) -> int:
    """A node's main: init, build, run, close; returns the exit status.

    An error of `errors` or a ParameterError while building is one FATAL line
    and status 1, no traceback. While running, `close` is always called.
    SIGINT and SIGTERM shut the node down as rospy's own handlers would, but
    from a thread of their own (:func:`install_shutdown_signals`).
    """
    import sys

    import rosgraph
    import rospy
    too_large = oversized_int_params(sys.argv[1:])
    if too_large:
        # rospy.init_node would die in XML-RPC with an OverflowError traceback
        print(f"[FATAL] {name}: {too_large}", file=sys.stderr)
        return 1
    uri = rosgraph.get_master_uri()
    bad_uri = master_uri_problem(uri)
    if bad_uri:
        print(f"[FATAL] {name}: {bad_uri}", file=sys.stderr)
        return 1
    gone = (f"the ROS master at {uri} stopped answering while the node started: start "
            "roscore again, or point ROS_MASTER_URI at the one that runs")
    try:
        rospy.init_node(name, anonymous=anonymous, disable_signals=True)
    except OSError as error:
        # init_node sets the _name:=value parameters on the master at once
        # (otherwise it waits for one): none there is a refused connection
        print(f"[FATAL] {name}: no ROS master answers at {uri} "
              f"({error.strerror or error}), and the node sets its _name:=value parameters "
              "there: start roscore, or point ROS_MASTER_URI at the one that runs",
              file=sys.stderr)
        return 1
    except rospy.ROSInitException:
        # a master gone after the node registered: init_node cannot read
        # /use_sim_time ("Failed to initialize time")
        if rosgraph.is_master_online(uri):
            raise
        print(f"[FATAL] {name}: {gone}", file=sys.stderr)
        return 1
    install_shutdown_signals()
    install_type_mismatch_warnings()
    refused: tuple[type[BaseException], ...] = (ParameterError, *errors)
    try:
        node = build()
    except refused as error:
        rospy.logfatal("%s: %s%s", rospy.get_name(), error, forget_command_line_params())
        return 1
    except rospy.ROSInterruptException:
        return 0
    except OSError:
        # the master gone while the node reads its parameters
        if rosgraph.is_master_online(uri):
            raise
        rospy.logfatal("%s: %s", rospy.get_name(), gone)
        return 1
    try:
        run(node)
    except rospy.ROSException:
        # ROSInterruptException, or a publish racing the shutdown: the end
        # asked for, not a fault
        if not shutting_down():
            raise
    except refused as error:
        # a failure of the model while it ran (keeps_parameters) says nothing against them
        forgotten = "" if getattr(error, "keeps_parameters", False) \
            else forget_command_line_params()
        rospy.logfatal("%s: %s%s", rospy.get_name(), error, forgotten)
        return 1
    finally:
        if close is not None:
            close(node)
    return 0


def command_line_params(argv: Sequence[str]) -> list[str]:
    """The private parameters that ``_name:=value`` arguments of `argv` set
    (rospy.init_node puts them on the master), as ``~name``."""
    names = []
    for arg in argv:
        key, sep, _ = arg.partition(":=")
        if sep and key.startswith("_") and not key.startswith("__") and len(key) > 1:
            names.append("~" + key[1:])
    return names


def forget_command_line_params() -> str:
    """Delete from the master the private parameters this node's command line
    set, after a start that was refused: else they stay there, and every later
    start of the node's name meets the refused value again, from a command
    line that no longer gives it. Returns the words that say so ("" for none).
    """
    import sys

    import rospy
    removed = []
    for name in command_line_params(sys.argv[1:]):
        try:
            rospy.delete_param(name)
            removed.append(name)
        except (KeyError, OSError):  # gone already, or the master with it
            continue
    if not removed:
        return ""
    one = len(removed) == 1
    return (f" (this command line's {', '.join(removed)} {'is' if one else 'are'} taken off "
            f"the master again, so that a later start of {rospy.get_name()} does not meet "
            f"{'it' if one else 'them'})")

# rospy's words (rospy.internal, on the connecting thread, named by the topic)
# when a publisher's type differs from the subscriber's: it says so only to
# the log file and retries, so the node received nothing without a word
_TYPE_MISMATCH = re.compile(r"topic types do not match: \[([^\]]+)\] vs\. \[([^\]]+)\]")


def type_mismatch_warning(message: str, topic: str) -> str | None:
    """What to say for a record of rospy's connection log, if it is a
    publisher of another type on subscribed `topic`; else None."""
    match = _TYPE_MISMATCH.search(message)
    if match is None:
        return None
    ours, theirs = match.groups()
    return (f"a publisher of {theirs} on {topic}, which this node subscribes as {ours}: its "
            "messages are not received (a publisher of the wrong type)")


def install_type_mismatch_warnings() -> None:
    """Warn once per topic and type (rospy.logwarn) when a publisher of
    another type is refused by one of the node's subscribers."""
    import logging

    import rospy
    said: set[str] = set()

    class Handler(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            try:
                warning = type_mismatch_warning(record.getMessage(), record.threadName or "?")
            except Exception:  # a record of another form: not ours to judge
                return
            if warning is not None and warning not in said:
                said.add(warning)
                rospy.logwarn("%s: %s", rospy.get_name(), warning)

    logging.getLogger("rospy.internal").addHandler(Handler(logging.ERROR))


def install_shutdown_signals() -> None:
    """SIGINT and SIGTERM call ``rospy.signal_shutdown`` from a new thread.

    rospy's own handler runs the shutdown (closing every topic) inside the
    main thread at whatever point the signal interrupts it. When that point
    holds a lock the shutdown needs (a publisher's connection lock in the
    middle of ``publish``, say), the node deadlocks: a Ctrl-C that never
    ends. From a thread of its own the shutdown just waits for the lock. A
    second signal while the first shutdown is still under way ends the
    process at once with status 128 + signal.
    """
    import os
    import signal
    import threading

    import rospy
    pending: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        if pending:
            os._exit(128 + signum)
        pending.append(signum)
        reason = f"signal {signal.Signals(signum).name}"
        threading.Thread(target=rospy.signal_shutdown, args=(reason,), daemon=True,
                         name="shutdown").start()

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, handler)

    # A timer thread that publishes while the shutdown closes the topics gets
    # "publish() to a closed topic": the end asked for, not a fault to print.
    previous_hook = threading.excepthook

    def excepthook(args: Any) -> None:
        if issubclass(args.exc_type, rospy.ROSException) and shutting_down():
            return
        previous_hook(args)

    threading.excepthook = excepthook
