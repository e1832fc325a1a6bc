"""ROS messages of any installed type mapped field by field to FMU variables,
by configuration (``~inputs`` and ``~outputs`` of fmi_adapter_node).

The configuration is a mapping keyed by topic name (so that rosparam files
merge), each entry::

    velDes:                                   # the topic (remappable)
      type: geometry_msgs/TwistStamped        # any installed message type
      fields:                                 # message field: component.variable
        twist.linear.x: filter.v_des
        twist.angular.z: filter.w_des
      use_header_stamp: false                 # inputs: sample at the stamp (else at arrival)
    sim_truth:
      type: as_sim/CasterTruth
      rate: 100.0                             # outputs: Hz (default: every update)
      frame_id: base_link                     # outputs: header.frame_id
      fields:
        pose.theta: plant.theta
        caster_angle[1]: plant.phi_RF         # an element of an array field
      topic: /sim_truth                       # optional: a name with slashes

A field path walks nested messages with dots and array elements with
``[i]``; it must end at a number or a bool. Kinds must fit exactly: a
float field feeds a Real variable, an integer field an Integer or Real
one, a bool a Boolean; outputs the other way round. An output whose message
has a ``header`` gets the FMU time as its stamp (and ``frame_id``).

Everything is checked when the mapping is made, before the node runs: a
type that is not installed, a field the type lacks (with the fields it
has), a variable that no FMU has (with the close names), an input that a
connection drives, kinds that do not fit. The message classes come from
genpy (``roslib.message``); no master is needed.
"""
from __future__ import annotations

import importlib
import math
import operator
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from .errors import FMIAdapterError, close_names
from .fmu_instance import BOOLEAN, INTEGER, REAL

__all__ = ["MessageMappingError", "InputMapping", "OutputMapping", "message_class",
           "read_inputs", "read_outputs", "field_spec", "std_message",
           "check_distinct_topics"]

INPUT_KEYS = ("type", "fields", "topic", "use_header_stamp")
OUTPUT_KEYS = ("type", "fields", "topic", "rate", "frame_id")
_PART = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)(?:\[(\d+)\])?$")
FIELD_KIND = {
    "float32": REAL, "float64": REAL,
    "int8": INTEGER, "int16": INTEGER, "int32": INTEGER, "int64": INTEGER, "uint8": INTEGER,
    "uint16": INTEGER, "uint32": INTEGER, "uint64": INTEGER, "byte": INTEGER, "char": INTEGER,
    "bool": BOOLEAN,
}
# (kind of the value's source, kind of its destination) that carry every value exactly
FITS = {(REAL, REAL), (INTEGER, REAL), (INTEGER, INTEGER), (BOOLEAN, BOOLEAN)}
KIND_WORD = {REAL: "Real", INTEGER: "Integer", BOOLEAN: "Boolean", None: "untyped"}


# The std_msgs type of a variable's own topic, by its FMI type: the message of
# the same width, so that every value the variable takes travels exactly.
_STD_MESSAGE = {
    "Real": "Float64", "Float64": "Float64", "Float32": "Float32", "Integer": "Int32",
    "Int8": "Int8", "UInt8": "UInt8", "Int16": "Int16", "UInt16": "UInt16", "Int32": "Int32",
    "UInt32": "UInt32", "Int64": "Int64", "UInt64": "UInt64", "Boolean": "Bool",
}
_INT32 = (-2**31, 2**31 - 1)


def std_message(variable: Any) -> Any:
    """The std_msgs class of the topic of its own that carries the values of
    `variable` (a fmi_adapter.variables.Variable), or None for a type the
    adapter does not map. An Enumeration travels as std_msgs/Int32 when its
    items fit one (they do in FMI 2.0, whose Enumerations are Integers), else
    as Int64; the FMI 3.0 API reads it as an Int64 all the same."""
    if variable.vtype is None:
        return None
    if variable.type_name == "Enumeration":
        values = list(variable.items) if variable.items else [variable.low, variable.high]
        name = "Int32" if all(_INT32[0] <= v <= _INT32[1] for v in values) else "Int64"
    else:
        name = _STD_MESSAGE[variable.type_name]
    import std_msgs.msg
    return getattr(std_msgs.msg, name)


class MessageMappingError(FMIAdapterError):
    """A message mapping that cannot work; the message names the parameter,
    the topic, the field or the variable."""



def message_class(type_name: Any, where: str) -> Any:
    """The genpy class of message type ``package/Type``.

    Raises:
        MessageMappingError: not of that form, or not installed (with the
            close type names of the package).
    """
    if not isinstance(type_name, str) or type_name.count("/") != 1:
        raise MessageMappingError(f"{where}: {type_name!r} is not a message type "
                                  "<package>/<Type> (geometry_msgs/TwistStamped, say)")
    from roslib.message import get_message_class
    cls = get_message_class(type_name)
    if cls is not None:
        return cls
    package, name = type_name.split("/")
    try:
        module = importlib.import_module(f"{package}.msg")
    except ImportError:
        raise MessageMappingError(f"{where}: no message package {package!r} is installed "
                                  f"(for {type_name!r})") from None
    known = sorted(n for n in dir(module) if not n.startswith("_")
                   and hasattr(getattr(module, n), "_type"))
    raise MessageMappingError(f"{where}: package {package!r} has no message {name!r}"
                              f"{close_names(name, known)}")


@dataclass(frozen=True)
class FieldSpec:
    """A checked path to a scalar field: its parts (names, indices), ROS type and kind."""

    path: str
    parts: tuple          # ("twist", "linear", "x") or ("caster_angle", 1)
    ros_type: str
    kind: str
    arrays: tuple = ()    # (prefix of parts, index) of the array elements on the way


def field_spec(cls: Any, path: Any, where: str) -> FieldSpec:
    """The field `path` of message class `cls`, checked.

    Raises:
        MessageMappingError: a malformed path, a field the type lacks (with
            the fields it has), an index into a non-array or past a fixed
            length, or a path that does not end at a number or a bool.
    """
    if not isinstance(path, str) or not path:
        raise MessageMappingError(f"{where}: {path!r} is not a field path (twist.linear.x)")
    parts: list = []
    arrays: list = []
    current: Any = cls
    type_name = cls._type
    names = path.split(".")
    for k, raw in enumerate(names):
        match = _PART.match(raw)
        if not match:
            raise MessageMappingError(f"{where}: {path!r}: {raw!r} is not a field name "
                                      "(with an optional [index])")
        name, index = match.group(1), match.group(2)
        if current is None:
            raise MessageMappingError(f"{where}: {path!r}: {'.'.join(names[:k])} is a "
                                      f"{type_name}, which has no fields")
        slots = list(current.__slots__)
        if name not in slots:
            raise MessageMappingError(
                f"{where}: {current._type} has no field {name!r}{close_names(name, slots)} (its "
                f"fields: {', '.join(slots)})" + (f", in {path!r}" if len(names) > 1 else ""))
        type_name = current._slot_types[slots.index(name)]
        parts.append(name)
        array = re.match(r"^(.+)\[(\d*)\]$", type_name)
        if index is not None:
            if not array:
                raise MessageMappingError(f"{where}: {path!r}: {name} is a {type_name}, "
                                          "not an array")
            base, length = array.group(1), array.group(2)
            if length and int(index) >= int(length):
                raise MessageMappingError(f"{where}: {path!r}: {name} has {length} elements "
                                          f"(indices 0 to {int(length) - 1})")
            if base in ("uint8", "char"):
                raise MessageMappingError(f"{where}: {path!r}: {name} is a {type_name}, which "
                                          "genpy keeps as bytes; map another field")
            arrays.append((tuple(parts), int(index)))
            parts.append(int(index))
            type_name = base
        elif array:
            raise MessageMappingError(f"{where}: {path!r}: {name} is an array ({type_name}); "
                                      f"give an element, {name}[0]")
        current = None
        if type_name not in FIELD_KIND and "/" in type_name:
            from roslib.message import get_message_class
            current = get_message_class(type_name)
    kind = FIELD_KIND.get(type_name)
    if kind is None:
        if current is not None:
            raise MessageMappingError(f"{where}: {path!r} is a {type_name} message, not a "
                                      "number or a bool: map its fields")
        raise MessageMappingError(f"{where}: {path!r} is a {type_name}, not a number or a bool")
    return FieldSpec(path, tuple(parts), type_name, kind, tuple(arrays))


def _getter(spec: FieldSpec) -> Callable[[Any], Any]:
    steps: list = []
    run: list[str] = []
    for part in spec.parts:
        if isinstance(part, int):
            steps.append(operator.attrgetter(".".join(run)))
            steps.append(operator.itemgetter(part))
            run = []
        else:
            run.append(part)
    if run:
        steps.append(operator.attrgetter(".".join(run)))
    if len(steps) == 1:
        return steps[0]

    def get(msg: Any) -> Any:
        value = msg
        for step in steps:
            value = step(value)
        return value
    return get


def _setter(spec: FieldSpec) -> Callable[[Any, Any], None]:
    *head, last = spec.parts
    parent = _getter(FieldSpec(spec.path, tuple(head), "", "")) if head else (lambda m: m)
    if isinstance(last, int):
        return lambda msg, value: parent(msg).__setitem__(last, value)
    return lambda msg, value: setattr(parent(msg), last, value)


@dataclass
class _Mapping:
    """What inputs and outputs share: a topic, a type, fields and variables."""

    key: str
    topic: str
    type_name: str
    cls: Any
    fields: list[FieldSpec]
    variables: list[tuple[str, str]]
    kinds: list[str | None] = field(default_factory=list)


def _common(key: Any, entry: Any, keys: tuple, where: str, system: Any, role: str) -> _Mapping:
    if not isinstance(entry, Mapping):
        raise MessageMappingError(f"{where}: a mapping with the keys {', '.join(keys)}")
    for k in entry:
        if k not in keys:
            raise MessageMappingError(f"{where}: unknown key {k!r}{close_names(str(k), keys)} "
                                      f"(the keys are {', '.join(keys)})")
    cls = message_class(entry.get("type"), f"{where}/type")
    fields = entry.get("fields")
    if not isinstance(fields, Mapping) or not fields:
        raise MessageMappingError(f"{where}/fields: required: a mapping of message fields to "
                                  "<component>.<variable>")
    topic = entry.get("topic", key)
    if not isinstance(topic, str) or not topic.strip():
        raise MessageMappingError(f"{where}/topic: {topic!r} is not a topic name")
    from rosgraph.names import is_legal_name
    if not is_legal_name(topic.strip()) or topic.strip().rstrip("/") != topic.strip():
        # else rospy registers it with the master only to be refused, and the node runs on
        source = f"{where}/topic" if "topic" in entry else where
        raise MessageMappingError(f"{source}: {topic!r} is not a legal ROS topic name (letters, "
                                  "digits, '_' and '/' between names, each starting with a "
                                  "letter; '~' for the node's own)")
    specs, variables, kinds = [], [], []
    from .system import qualified
    from .system_description import SystemDescriptionError
    for path, variable in fields.items():
        spec = field_spec(cls, path, f"{where}/fields")
        try:
            end = qualified(variable)
            causality = system.causality(end)
            variable_info = system.variable(end)
        except SystemDescriptionError as error:
            raise MessageMappingError(f"{where}/fields/{path}: {error}") from None
        name = ".".join(end)
        kind = variable_info.kind
        if kind is None:
            raise MessageMappingError(f"{where}/fields/{path}: {name} is "
                                      f"{variable_info.describe()}")
        if role == "input":
            if causality != "input":
                raise MessageMappingError(f"{where}/fields/{path}: {name} is not an input (its "
                                          f"causality is {causality}); ~inputs feed inputs")
            if end in {c.target for c in system.description.connections}:
                raise MessageMappingError(f"{where}/fields/{path}: input {name} is driven by a "
                                          "connection; it cannot take a topic too")
            pair = (spec.kind, kind)
        else:
            if causality != "output":
                raise MessageMappingError(f"{where}/fields/{path}: {name} is not an output (its "
                                          f"causality is {causality}); ~outputs read outputs")
            pair = (kind, spec.kind)
        if pair not in FITS:
            source, target = (f"{spec.ros_type} field {path}", f"{KIND_WORD[kind]} {name}") \
                if role == "input" else (f"{KIND_WORD[kind]} {name}",
                                         f"{spec.ros_type} field {path}")
            raise MessageMappingError(f"{where}/fields/{path}: type mismatch: the {source} "
                                      f"cannot carry its values to the {target} exactly")
        specs.append(spec)
        variables.append(end)
        kinds.append(kind)
    return _Mapping(str(key), topic.strip(), cls._type, cls, specs, variables, kinds)


class InputMapping:
    """A topic whose messages set FMU inputs, field by field.

    Attributes:
        topic, cls: the topic and its message class.
        use_header_stamp: sample at the message's header stamp (else at arrival).
    """

    def __init__(self, m: _Mapping, use_header_stamp: bool):
        self.key, self.topic, self.cls, self.type_name = m.key, m.topic, m.cls, m.type_name
        self.fields, self.variables, self.kinds = m.fields, m.variables, m.kinds
        self.use_header_stamp = use_header_stamp
        self._get = [_getter(spec) for spec in m.fields]

    def values(self, msg: Any) -> list:
        """The mapped fields of `msg`, in the order of :attr:`variables`."""
        return [get(msg) for get in self._get]

    def real_only(self) -> bool:
        """Whether every variable is Real (one input_setter serves them all)."""
        return all(kind == REAL for kind in self.kinds)


class OutputMapping:
    """A topic published from FMU outputs at a rate, stamped with the FMU time.

    Attributes:
        topic, cls: the topic and its message class.
        rate: Hz, or None for every update of the node.
        frame_id: put into the header (when the message has one).
    """

    def __init__(self, m: _Mapping, rate: float | None, frame_id: str):
        self.key, self.topic, self.cls, self.type_name = m.key, m.topic, m.cls, m.type_name
        self.fields, self.variables, self.kinds = m.fields, m.variables, m.kinds
        self.rate, self.frame_id = rate, frame_id
        self.has_header = "header" in m.cls.__slots__ and \
            m.cls._slot_types[list(m.cls.__slots__).index("header")] == "std_msgs/Header"
        self._set = [_setter(spec) for spec in m.fields]
        self._convert = [float if spec.kind == REAL else (bool if spec.kind == BOOLEAN else int)
                         for spec in m.fields]
        self.message = self._template()

    def _template(self) -> Any:
        """One message to fill and publish again and again (publish serialises at once)."""
        msg = self.cls()
        for spec in self.fields:  # variable-length arrays: long enough for the elements mapped
            for prefix, index in spec.arrays:
                array = _getter(FieldSpec("", prefix, "", ""))(msg)
                if len(array) <= index:
                    array.extend([0] * (index + 1 - len(array)))
        if self.has_header:
            msg.header.frame_id = self.frame_id
        return msg

    def fill(self, values: tuple, stamp_ns: int) -> Any:
        """The message with `values` (in the order of :attr:`variables`) and the stamp."""
        msg = self.message
        for put, convert, value in zip(self._set, self._convert, values, strict=True):
            put(msg, convert(value))
        if self.has_header:
            msg.header.stamp.secs, msg.header.stamp.nsecs = divmod(stamp_ns, 1_000_000_000)
        return msg


def _entries(config: Any, where: str) -> Mapping:
    if config is None:
        return {}
    if not isinstance(config, Mapping):
        raise MessageMappingError(f"{where}: a mapping of topic names to "
                                  "{type: ..., fields: {...}}")
    return config


def read_inputs(config: Any, system: Any, where: str = "~inputs") -> list[InputMapping]:
    """The input mappings of `config` (module docstring) onto `system` (an FMISystem).

    Raises:
        MessageMappingError: the first problem, named; also an input that
            two topics (or two fields) would set.
    """
    mappings: list[InputMapping] = []
    seen: dict[str, str] = {}
    for key, entry in _entries(config, where).items():
        here = f"{where}/{key}"
        m = _common(key, entry, INPUT_KEYS, here, system, "input")
        stamp = entry.get("use_header_stamp", False)
        if not isinstance(stamp, bool):
            raise MessageMappingError(f"{here}/use_header_stamp = {stamp!r}: true or false")
        if stamp and "header" not in m.cls.__slots__:
            raise MessageMappingError(f"{here}/use_header_stamp: {m.type_name} has no header")
        for variable, spec in zip(m.variables, m.fields, strict=True):
            name = ".".join(variable)
            if name in seen:
                raise MessageMappingError(f"{here}/fields/{spec.path}: input {name} is set by "
                                          f"{seen[name]} already; an input takes one source")
            seen[name] = f"{here}/fields/{spec.path}"
        mappings.append(InputMapping(m, stamp))
    return mappings


def read_outputs(config: Any, system: Any, where: str = "~outputs") -> list[OutputMapping]:
    """The output mappings of `config` (module docstring) from `system` (an FMISystem).

    Raises:
        MessageMappingError: the first problem, named.
    """
    mappings = []
    for key, entry in _entries(config, where).items():
        here = f"{where}/{key}"
        m = _common(key, entry, OUTPUT_KEYS, here, system, "output")
        rate = entry.get("rate")
        if rate is not None and (isinstance(rate, bool) or not isinstance(rate, (int, float))
                                 or not math.isfinite(rate) or not 0.0 < rate <= 10000.0):
            raise MessageMappingError(f"{here}/rate = {rate!r} is invalid: it must be a number "
                                      "in (0, 10000] Hz")
        frame_id = entry.get("frame_id", "")
        if not isinstance(frame_id, str):
            raise MessageMappingError(f"{here}/frame_id = {frame_id!r}: a string")
        mapping = OutputMapping(m, float(rate) if rate is not None else None, frame_id)
        if frame_id and not mapping.has_header:
            raise MessageMappingError(f"{here}/frame_id = {frame_id!r}: {m.type_name} has no "
                                      "header to carry it")
        mappings.append(mapping)
    return mappings


def check_distinct_topics(inputs: list[InputMapping], outputs: list[OutputMapping],
                          resolve: Callable[[str], str],
                          where: tuple[str, str] = ("~inputs", "~outputs")) -> None:
    """Refuse two mappings on one topic (two publishers of the node, a
    subscriber of its own output, or two types on one name).

    Args:
        inputs, outputs: the mappings of :func:`read_inputs`, :func:`read_outputs`.
        resolve: the node's name resolution (``rospy.resolve_name``).
        where: the parameters' names, for the message.

    Raises:
        MessageMappingError: naming the topic and both entries.
    """
    seen: dict[str, str] = {}
    tables: tuple[tuple[str, list[Any]], ...] = ((where[0], inputs), (where[1], outputs))
    for param, mappings in tables:
        for m in mappings:
            topic = resolve(m.topic)
            if topic in seen:
                raise MessageMappingError(f"{param}/{m.key}: topic {topic} is {seen[topic]}'s "
                                          "already; a topic takes one mapping")
            seen[topic] = f"{param}/{m.key}"
