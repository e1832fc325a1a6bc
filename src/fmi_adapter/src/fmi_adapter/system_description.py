"""What a system of connected FMUs is, read from an SSP System Structure
Description (``.ssd``, or an ``.ssp`` archive holding one) or from the same
content as a mapping (rosparam YAML).

The mapping form::

    name: DevKit                     # optional
    step_size: 0.001                 # s, optional: the master step
    stop_time: 13.0                  # s, optional: a run's default length
    components:                      # in the order they are declared
      filter:
        fmu: package://path_filter/PathFilter.fmu
        step_size: 0.001             # s, optional: this FMU's communication step
        parameters: {w_max: 100.0}   # start values of its variables
      plant:
        fmu: DevKitPlant.fmu         # relative: to the file it is read from
    connections:                     # output -> input
      - filter.v_fil -> plant.v_cmd
      - [filter.w_fil, plant.w_cmd]  # the same as a pair
    connectors:                      # optional: the system's own interface
      v_des: filter.v_des            # (its kind is that of the variable)

The SSD form is the standard's: ``ssd:Component`` elements with ``source``
URIs and inline ``ssd:ParameterBindings``; ``ssd:Connection`` elements
between component connectors (output to input), and between the system's
connectors and its components' (the interface). Step sizes, which SSP 1.0
leaves to the tool, are an annotation of type :data:`ANNOTATION_TYPE` on the
system or on a component: ``<fa:Step size="0.001"/>`` in the namespace
:data:`ANNOTATION_NS`. fmpy's SSP reader parses the structure; this module
checks it.

FMU sources are URIs: a path relative to the description's folder, an
absolute path, ``file://...``, or ``package://<package>/<path>``, a file in
the share folder of a ROS package (devel or install space), found with
catkin's workspace search (no master needed).

Everything here is plain Python; a description that cannot be right is a
:class:`SystemDescriptionError` naming the file, the component and the
variable, with the close names where a name is unknown. Whether the FMUs
have the variables is :class:`fmi_adapter.system.FMISystem`'s to check.
"""
from __future__ import annotations

import math
import os
import re
import urllib.parse
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .errors import FMIAdapterError, close_names

ANNOTATION_TYPE = "org.ros.fmi_adapter"
ANNOTATION_NS = "http://wiki.ros.org/fmi_adapter"
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_CONNECTION = re.compile(r"^\s*(\S+)\s*->\s*(\S+)\s*$")

SYSTEM_KEYS = ("name", "step_size", "stop_time", "components", "connections", "connectors")
COMPONENT_KEYS = ("fmu", "step_size", "parameters")


class SystemDescriptionError(FMIAdapterError):
    """A system description that cannot be read or cannot be right."""


@dataclass(frozen=True)
class Component:
    """One FMU of a system.

    Args:
        name: its name in the system (a ROS name: letters, digits, '_').
        source: its FMU as written (a URI or a path).
        path: the FMU file it resolves to.
        parameters: start values by variable name.
        step_size: its communication step, s (None: the system's, else the FMU's own).
        declared: an SSD's connectors of the component, (name, kind, type)
            each (type: Real, Integer, Boolean, ... or None), checked
            against its FMU; not part of what the system is.
    """

    name: str
    source: str
    path: str
    parameters: dict[str, Any] = field(default_factory=dict)
    step_size: float | None = None
    declared: tuple[tuple[str, str, str | None], ...] = field(default=(), compare=False)


@dataclass(frozen=True)
class Connection:
    """An output of one component into an input of another: ``(component, variable)`` each."""

    source: tuple[str, str]
    target: tuple[str, str]

    def __str__(self) -> str:
        return f"{'.'.join(self.source)} -> {'.'.join(self.target)}"


@dataclass(frozen=True)
class Connector:
    """A connector of the system itself, bound to a component's variable."""

    name: str
    component: str
    variable: str
    kind: str | None = None   # as declared in an SSD (input, output, parameter); None: the variable's


@dataclass(frozen=True)
class SystemDescription:
    """The FMUs of a system, their connections and the system's interface.

    Args:
        name: the system's name.
        components: the FMUs, in the order declared.
        connections: output-to-input connections between them.
        connectors: the system's own connectors (an importer's view of it).
        step_size: the master step, s (None: the smallest of the components').
        origin: where it was read from, for messages.
        stop_time: a run's default length, s (an importer's default experiment).
    """

    name: str
    components: tuple[Component, ...]
    connections: tuple[Connection, ...] = ()
    connectors: tuple[Connector, ...] = ()
    step_size: float | None = None
    origin: str = "the system description"
    stop_time: float | None = None

    def component(self, name: str) -> Component:
        """The component `name`.

        Raises:
            SystemDescriptionError: there is none, with the close names.
        """
        for c in self.components:
            if c.name == name:
                return c
        names = [c.name for c in self.components]
        raise SystemDescriptionError(f"{self.origin}: no component {name!r}{close_names(name, names)} "
                                     f"(the components are {', '.join(names)})")



# ------------------------------------------------------------------ sources
def find_in_package_share(package: str, relative: str) -> str | None:
    """`relative` in the share folder of ROS package `package` (devel or
    install space of CMAKE_PREFIX_PATH), or None."""
    try:
        from catkin.find_in_workspaces import find_in_workspaces
    except ImportError:  # pragma: no cover - catkin is there wherever ROS is
        return None
    found = find_in_workspaces(search_dirs=["share"], project=package, path=relative,
                               first_match_only=True)
    return found[0] if found else None


Resolver = Callable[[str, str], str]


def resolve_source(source: str, base_dir: str,
                   find: Callable[[str, str], str | None] = find_in_package_share) -> str:
    """The file an FMU source URI names.

    Args:
        source: a relative or absolute path, ``file://`` URI or
            ``package://<package>/<path>``.
        base_dir: the folder relative paths are taken from (the description's).
        find: looks up ``(package, path)``; catkin's workspace search by default.

    Raises:
        SystemDescriptionError: a package URI that no workspace holds, or a
            scheme other than file and package.
    """
    parsed = urllib.parse.urlparse(source)
    if parsed.scheme == "package":
        package, relative = parsed.netloc, parsed.path.lstrip("/")
        if not package or not relative:
            raise SystemDescriptionError(f"{source!r}: a package URI is "
                                         "package://<package>/<path in its share folder>")
        path = find(package, relative)
        if path is None:
            raise SystemDescriptionError(
                f"{source!r}: {relative} is not in the share folder of package {package!r} in "
                "any workspace of CMAKE_PREFIX_PATH (built? devel/setup.bash sourced?)")
        return path
    if parsed.scheme == "file":
        return urllib.parse.unquote(parsed.path)
    if parsed.scheme and len(parsed.scheme) > 1:  # not a Windows drive letter
        raise SystemDescriptionError(f"{source!r}: FMU sources are paths, file:// or "
                                     f"package:// URIs, not {parsed.scheme}://")
    return os.path.normpath(os.path.join(base_dir, source))


# ------------------------------------------------------------------ checks
def _step(value: Any, what: str) -> float | None:
    if value is None:
        return None
    try:
        step = float(value)
    except (TypeError, ValueError):
        raise SystemDescriptionError(f"{what} = {value!r} is invalid: it must be a number of "
                                     "seconds > 0") from None
    if isinstance(value, bool) or not (math.isfinite(step) and step > 0.0):
        raise SystemDescriptionError(f"{what} = {value!r} is invalid: it must be a number of "
                                     "seconds > 0")
    return step


def _unknown_keys(given: Mapping, known: Sequence[str], where: str) -> None:
    for key in given:
        if key not in known:
            raise SystemDescriptionError(f"{where}: unknown key {key!r}{close_names(str(key), known)} "
                                         f"(the keys are {', '.join(known)})")


def _qualified(text: Any, where: str) -> tuple[str, str]:
    """("component", "variable") of "component.variable" (the variable may hold dots)."""
    if not isinstance(text, str) or "." not in text.strip(". "):
        raise SystemDescriptionError(f"{where}: {text!r} is not <component>.<variable>")
    component, _, variable = text.strip().partition(".")
    if not component or not variable:
        raise SystemDescriptionError(f"{where}: {text!r} is not <component>.<variable>")
    return component, variable


def check(description: SystemDescription) -> SystemDescription:
    """What the description must satisfy whatever its FMUs: names, no input
    connected twice, connections and connectors naming components there are.

    Raises:
        SystemDescriptionError: the first problem, named.
    """
    where = description.origin
    if not description.components:
        raise SystemDescriptionError(f"{where}: the system has no components")
    seen: set[str] = set()
    for c in description.components:
        if not _NAME.match(c.name):
            raise SystemDescriptionError(
                f"{where}: component name {c.name!r} is invalid: it must be a ROS name "
                "(letters, digits, '_', not starting with a digit); it names its topics")
        if c.name in seen:
            raise SystemDescriptionError(f"{where}: component {c.name!r} is declared twice")
        seen.add(c.name)
    for conn in description.connections:
        for end in (conn.source, conn.target):
            description.component(end[0])
    fed: dict[tuple[str, str], Connection] = {}
    for conn in description.connections:
        if conn.target in fed:
            raise SystemDescriptionError(
                f"{where}: input {'.'.join(conn.target)} is connected twice: from "
                f"{'.'.join(fed[conn.target].source)} and from {'.'.join(conn.source)}; an "
                "input takes one output")
        fed[conn.target] = conn
    names: set[str] = set()
    for connector in description.connectors:
        description.component(connector.component)
        if connector.name in names:
            raise SystemDescriptionError(f"{where}: system connector {connector.name!r} is "
                                         "declared twice")
        names.add(connector.name)
    return description


# ------------------------------------------------------------ the mapping
def from_mapping(data: Any, origin: str = "~system", base_dir: str = ".",
                 resolve: Resolver | None = None) -> SystemDescription:
    """A system from its mapping form (module docstring), checked.

    Args:
        data: the mapping (a rosparam dict, or loaded YAML).
        origin: how messages name it (a parameter or file name).
        base_dir: the folder of relative FMU paths.
        resolve: ``(source, base_dir) -> path``; :func:`resolve_source` by default.

    Raises:
        SystemDescriptionError: a missing or unknown key, a value of the
            wrong type, or what :func:`check` refuses.
    """
    resolve = resolve or resolve_source
    if not isinstance(data, Mapping):
        raise SystemDescriptionError(f"{origin}: a system is a mapping with the keys "
                                     f"{', '.join(SYSTEM_KEYS)}, not {type(data).__name__}")
    _unknown_keys(data, SYSTEM_KEYS, origin)
    components_data = data.get("components")
    if not isinstance(components_data, Mapping) or not components_data:
        raise SystemDescriptionError(f"{origin}/components: required: a mapping of component "
                                     "names to {fmu: ..., parameters: ..., step_size: ...}")
    components = []
    for name, spec in components_data.items():
        where = f"{origin}/components/{name}"
        if not isinstance(spec, Mapping):
            raise SystemDescriptionError(f"{where}: a component is a mapping with the keys "
                                         f"{', '.join(COMPONENT_KEYS)}")
        _unknown_keys(spec, COMPONENT_KEYS, where)
        source = spec.get("fmu")
        if not isinstance(source, str) or not source.strip():
            raise SystemDescriptionError(f"{where}/fmu: required: the FMU's path or URI")
        parameters = spec.get("parameters") or {}
        if not isinstance(parameters, Mapping):
            raise SystemDescriptionError(f"{where}/parameters: a mapping of variable names to "
                                         "values")
        try:
            path = resolve(source, base_dir)
        except SystemDescriptionError as error:
            raise SystemDescriptionError(f"{where}/fmu: {error}") from None
        components.append(Component(str(name), source, path, dict(parameters),
                                    _step(spec.get("step_size"), f"{where}/step_size")))
    connections = []
    raw = data.get("connections") or []
    if not isinstance(raw, Sequence) or isinstance(raw, str):
        raise SystemDescriptionError(f"{origin}/connections: a list of "
                                     "'<component>.<output> -> <component>.<input>'")
    for k, item in enumerate(raw):
        where = f"{origin}/connections[{k}]"
        if isinstance(item, str):
            match = _CONNECTION.match(item)
            if not match:
                raise SystemDescriptionError(f"{where}: {item!r} is not "
                                             "'<component>.<output> -> <component>.<input>'")
            ends = match.groups()
        elif isinstance(item, Sequence) and len(item) == 2:
            ends = tuple(item)
        else:
            raise SystemDescriptionError(f"{where}: {item!r} is not "
                                         "'<component>.<output> -> <component>.<input>' "
                                         "or a pair [output, input]")
        connections.append(Connection(_qualified(ends[0], where), _qualified(ends[1], where)))
    connectors = []
    raw_connectors = data.get("connectors") or {}
    if not isinstance(raw_connectors, Mapping):
        raise SystemDescriptionError(f"{origin}/connectors: a mapping of connector names to "
                                     "<component>.<variable>")
    for name, target in raw_connectors.items():
        component, variable = _qualified(target, f"{origin}/connectors/{name}")
        connectors.append(Connector(str(name), component, variable))
    name = data.get("name", "system")
    return check(SystemDescription(str(name), tuple(components), tuple(connections),
                                   tuple(connectors),
                                   _step(data.get("step_size"), f"{origin}/step_size"), origin,
                                   _step(data.get("stop_time"), f"{origin}/stop_time")))


# ---------------------------------------------------------------------- SSD
def _annotated_step(element: Any, ns: dict[str, str], where: str) -> float | None:
    for annotation in element.findall("ssd:Annotations/ssc:Annotation", namespaces=ns):
        if annotation.get("type") != ANNOTATION_TYPE:
            continue
        step = annotation.find(f"{{{ANNOTATION_NS}}}Step")
        if step is not None:
            return _step(step.get("size"), f"{where}: annotation {ANNOTATION_TYPE} Step size")
    return None


def _parameter_value(parameter: Any, where: str) -> Any:
    """The value of an ssv:Parameter read by fmpy, as Python would write it.

    The SSP schema checks the SSV elements inside an SSD laxly, so a value
    its type cannot hold reaches this point and is refused here.

    Raises:
        SystemDescriptionError: the value is not of the parameter's type.
    """
    kind, value = parameter.type, parameter.value
    try:
        if kind == "Real":
            return float(value)
        if kind in ("Integer", "Enumeration"):
            return int(value)
    except (TypeError, ValueError):
        allowed = "a number" if kind == "Real" else "a whole number"
        raise SystemDescriptionError(f"{where} parameter {parameter.name!r}: ssv:{kind} value "
                                     f"{value!r} is invalid: it must be {allowed}") from None
    if kind == "Boolean":
        text = str(value).strip().lower()
        if text not in ("true", "false", "1", "0"):
            raise SystemDescriptionError(f"{where} parameter {parameter.name!r}: ssv:Boolean "
                                         f"value {value!r} is invalid: it must be true, false, "
                                         "1 or 0")
        return text in ("true", "1")
    return value


def read_ssd(path: str, resolve: Resolver | None = None) -> SystemDescription:
    """A system from an SSD file (or the SystemStructure.ssd of an .ssp
    archive), validated against the SSP 1.0 schema and checked.

    Raises:
        SystemDescriptionError: the file is missing, not XML, not valid SSD,
            nests systems, uses a transformation on a connection, or breaks
            what :func:`check` requires.
    """
    import zipfile

    from fmpy.ssp.ssd import handle_system, ns, validate_tree
    from lxml import etree
    resolve = resolve or resolve_source
    if not os.path.isfile(path):
        raise SystemDescriptionError(f"system description not found: {path}")
    try:
        if zipfile.is_zipfile(path):
            with zipfile.ZipFile(path) as archive:
                root = etree.fromstring(archive.read("SystemStructure.ssd"))
        else:
            root = etree.parse(path).getroot()
    except (OSError, KeyError, etree.XMLSyntaxError) as error:
        raise SystemDescriptionError(f"{path}: cannot be read as an SSD: {error}") from None
    try:
        validate_tree(root, "SystemStructureDescription.xsd")
    except Exception as error:  # fmpy raises a bare Exception with the schema's log
        raise SystemDescriptionError(f"{path}: {error}") from None
    system_element = root.find("ssd:System", namespaces=ns)
    system = handle_system(system_element, filename=path)
    base_dir = os.path.dirname(os.path.abspath(path))
    component_elements = {c.get("name"): c for c in
                          system_element.findall("ssd:Elements/ssd:Component", namespaces=ns)}
    components = []
    for element in system.elements:
        if element.__class__.__name__ != "Component":
            raise SystemDescriptionError(f"{path}: element {element.name!r} is a "
                                         f"{element.__class__.__name__}; only components "
                                         "(FMUs) are run, no nested systems")
        where = f"{path}: component {element.name!r}"
        if element.type not in (None, "application/x-fmu-sharedlibrary"):
            raise SystemDescriptionError(f"{where} is of type {element.type}; only FMUs "
                                         "(application/x-fmu-sharedlibrary) are run")
        parameters: dict[str, Any] = {}
        for binding in element.parameterBindings:
            prefix = binding.prefix or ""
            if binding.parameterMapping:
                raise SystemDescriptionError(f"{where}: parameter mappings (ssm) are not "
                                             "supported; give the values in ParameterValues")
            for parameter_set in binding.parameterValues:
                for parameter in parameter_set.parameters:
                    name = parameter.name[len(prefix):] if prefix and \
                        parameter.name.startswith(prefix) else parameter.name
                    parameters[name] = _parameter_value(parameter, where)
        try:
            fmu_path = resolve(element.source, base_dir)
        except SystemDescriptionError as error:
            raise SystemDescriptionError(f"{where}: {error}") from None
        own = component_elements[element.name]
        own_connectors = tuple(
            (c.get("name"), c.get("kind"),
             next((etree.QName(t).localname for t in c if isinstance(t.tag, str)
                   and t.tag.startswith(f"{{{ns['ssc']}}}")), None))
            for c in own.findall("ssd:Connectors/ssd:Connector", namespaces=ns))
        components.append(Component(element.name, element.source, fmu_path, parameters,
                                    _annotated_step(own, ns, where), own_connectors))
    kinds = {c.name: c.kind for c in system.connectors}
    connections, connectors = [], []
    for c in system.connections:
        if hasattr(c, "linearTransformation"):
            raise SystemDescriptionError(f"{path}: connection {c.startElement}.{c.startConnector}"
                                         f" -> {c.endElement}.{c.endConnector}: transformations "
                                         "on connections are not supported")
        if c.startElement and c.endElement:
            connections.append(Connection((c.startElement, c.startConnector),
                                          (c.endElement, c.endConnector)))
        elif c.startElement or c.endElement:  # the system's own connector and a component's
            own, element, connector = ((c.endConnector, c.startElement, c.startConnector)
                                       if c.startElement else
                                       (c.startConnector, c.endElement, c.endConnector))
            connectors.append(Connector(own, element, connector, kinds.get(own)))
        else:
            raise SystemDescriptionError(f"{path}: connection {c.startConnector} -> "
                                         f"{c.endConnector} joins two connectors of the system "
                                         "itself; nothing runs between them")
    declared = {c.name for c in connectors}
    for name in kinds:
        if name not in declared:
            raise SystemDescriptionError(f"{path}: system connector {name!r} is connected to "
                                         "no component")
    experiment = root.find("ssd:DefaultExperiment", namespaces=ns)
    stop_time = experiment.get("stopTime") if experiment is not None else None
    start_time = experiment.get("startTime") if experiment is not None else None
    stop = _step(stop_time, f"{path}: DefaultExperiment stopTime")
    if start_time is not None:
        # a startTime at or after stopTime describes a run of no length,
        # which was read as the stop time alone without a word
        try:
            start = float(start_time)
        except ValueError:
            start = math.nan
        if not math.isfinite(start) or (stop is not None and start >= stop):
            raise SystemDescriptionError(
                f"{path}: DefaultExperiment startTime = {start_time!r} is invalid: it must be "
                "a number" + (f" before stopTime = {stop_time!r}" if stop is not None else ""))
    return check(SystemDescription(system.name or root.get("name") or "system",
                                   tuple(components), tuple(connections), tuple(connectors),
                                   _annotated_step(system_element, ns, f"{path}: system"),
                                   path, stop))


def read_system(source: Any, origin: str = "~system", resolve: Resolver | None = None
                ) -> SystemDescription:
    """A system from what ``~system`` holds: the path of an ``.ssd``/``.ssp``
    file, of a YAML file of the mapping form, or the mapping itself.

    Raises:
        SystemDescriptionError: a file that is missing or unreadable, of an
            unknown kind, or a description that is not right.
    """
    if isinstance(source, Mapping):
        return from_mapping(source, origin, ".", resolve)
    if not isinstance(source, str) or not source.strip():
        raise SystemDescriptionError(f"{origin} = {source!r}: give the path of an .ssd, .ssp or "
                                     ".yaml file, or the system as a mapping")
    path = os.path.expanduser(source.strip())
    ext = os.path.splitext(path)[1].lower()
    if ext in (".ssd", ".ssp"):
        return read_ssd(path, resolve)
    if ext in (".yaml", ".yml"):
        import yaml
        try:
            with open(path, encoding="utf-8") as f:
                data = yaml.safe_load(f)
        except OSError as error:
            raise SystemDescriptionError(f"{origin}: cannot read {path}: "
                                         f"{error.strerror}") from None
        except yaml.YAMLError as error:
            raise SystemDescriptionError(f"{path} is not valid YAML: {error}") from None
        return from_mapping(data, path, os.path.dirname(os.path.abspath(path)), resolve)
    raise SystemDescriptionError(f"{origin} = {source!r}: the file must be an .ssd, .ssp or "
                                 ".yaml file")
