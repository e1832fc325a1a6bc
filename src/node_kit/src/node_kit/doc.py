"""Tables for the READMEs, made from the code: one home for every fact.

A README holds generated blocks between marker comments, each a line of its
own:

* ``<!-- params: MODULE:NAME [MODULE:NAME ...] -->`` ... ``<!-- /params -->``:
  a node's private parameters, from the :class:`node_kit.params.Param` specs
  the node reads (``NAME`` a tuple of them, a single spec, or a dotted name of
  a callable that returns them, such as ``PlantParams.specs``);
* ``<!-- launch-args: PATH -->`` ... ``<!-- /launch-args -->``: a launch
  file's arguments, from its ``<arg name default doc>`` elements (PATH from
  the repository's root; arguments with a fixed ``value`` are its own).

:func:`render` rewrites every block of a text; ``scripts/docs.py --write``
does it for the repository's Markdown files, ``--check`` says which differ,
and ``tests/node_kit/test_docs.py`` fails when one does. Plain Python, no
ROS; the referenced modules are imported.
"""
from __future__ import annotations

import importlib
import pathlib
import re
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from .params import Param

# Markers are lines of their own (a marker quoted in a sentence is text).
BLOCK = re.compile(r"^(?P<open><!-- (?P<kind>params|launch-args): (?P<refs>[^>\n]*?) -->\n)"
                   r"(?P<body>.*?)^(?P<close><!-- /(?P=kind) -->)$", re.DOTALL | re.MULTILINE)
# an opening marker without its closing one, or the other way round
MARKER = re.compile(r"^<!-- /?(params|launch-args)(:[^>\n]*)? -->$", re.MULTILINE)


class DocError(ValueError):
    """A marker that names nothing the code has, or a block left open."""


@dataclass(frozen=True)
class Block:
    """One generated block of a text: its kind, its references and where it is."""

    kind: str          # "params" or "launch-args"
    refs: tuple[str, ...]
    start: int         # the body's span in the text
    end: int


def blocks(text: str) -> Iterator[Block]:
    """The generated blocks of `text`, in order.

    Raises:
        DocError: a marker without its partner.
    """
    spans = []
    for m in BLOCK.finditer(text):
        spans.append((m.start(), m.end()))
        yield Block(m["kind"], tuple(m["refs"].split()), m.start("body"), m.end("body"))
    for m in MARKER.finditer(text):
        if not any(a <= m.start() < b for a, b in spans):
            raise DocError(f"marker {m[0]!r} at line {text.count(chr(10), 0, m.start()) + 1} "
                           "has no partner (a block is <!-- KIND: REF --> ... <!-- /KIND -->)")


# ------------------------------------------------------------------ parameters
def resolve(ref: str) -> tuple[Param, ...]:
    """The specs `ref` (``module:NAME``) names.

    Raises:
        DocError: no such module or name, or it holds no Param specs.
    """
    module_name, _, attr = ref.partition(":")
    if not module_name or not attr:
        raise DocError(f"{ref!r}: give MODULE:NAME (node_kit.doc)")
    try:
        value: Any = importlib.import_module(module_name)
    except ImportError as error:
        raise DocError(f"{ref!r}: cannot import {module_name}: {error}") from None
    for part in attr.split("."):
        if not hasattr(value, part):
            raise DocError(f"{ref!r}: {module_name} has no {attr} (did the name move?)")
        value = getattr(value, part)
    if callable(value) and not isinstance(value, Param):
        value = value()
    try:
        specs = (value,) if isinstance(value, Param) else tuple(value)
    except TypeError:
        specs = ()
    if not specs or not all(isinstance(s, Param) for s in specs):
        raise DocError(f"{ref!r} is not a Param spec or a sequence of them")
    return specs


def default_text(spec: Param) -> str:
    """A spec's default as a reader types it: ``0.5 s``, ``true``, ``"S_FIELD"``."""
    value = spec.default
    if value is None:
        return "unset"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"`{value}`" if value else '`""`'
    number = f"{value:g}" if isinstance(value, float) else str(value)
    return f"{number} {spec.unit}".strip()


def cell(text: str) -> str:
    """`text` fit for a Markdown table cell."""
    return " ".join(text.split()).replace("|", "\\|")


def markdown_table(params: Sequence[Param], prefix: str = "~") -> str:
    """The Markdown table of `params`: name, default (with its unit), what is
    allowed (in the words the node's error uses) and what it is.

    Example:
        >>> print(markdown_table([Param("rate", 100.0, float, "Hz", 0.0, 1000.0,
        ...                             low_open=True, doc="command rate")]))
        | parameter | default | allowed | meaning |
        | --- | --- | --- | --- |
        | `~rate` | 100 Hz | a number in (0, 1000] Hz | command rate |
        <BLANKLINE>
    """
    lines = ["| parameter | default | allowed | meaning |", "| --- | --- | --- | --- |"]
    for spec in params:
        lines.append(f"| `{prefix}{spec.name}` | {cell(default_text(spec))} | "
                     f"{cell(spec.allowed())} | {cell(spec.doc)} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ launch files
@dataclass(frozen=True)
class LaunchArg:
    """One argument a user may set: ``<arg name=... default=... doc=...>``."""

    name: str
    default: str | None  # None: required
    doc: str


def launch_args(path: str | pathlib.Path) -> list[LaunchArg]:
    """The arguments of a launch file a user may set (those with a fixed
    ``value`` are the file's own), in their order.

    Raises:
        DocError: the file cannot be read or parsed.
    """
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as error:
        raise DocError(f"cannot read the launch file {path}: {error}") from None
    return [LaunchArg(a.get("name", ""), a.get("default"), a.get("doc", ""))
            for a in root.iter("arg") if a.get("value") is None]


def launch_args_table(args: Sequence[LaunchArg]) -> str:
    """The Markdown table of a launch file's arguments."""
    lines = ["| argument | default | meaning |", "| --- | --- | --- |"]
    for arg in args:
        default = ("required" if arg.default is None
                   else f"`{arg.default}`" if arg.default else '`""`')
        lines.append(f"| `{arg.name}` | {cell(default)} | {cell(arg.doc)} |")
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------ rendering
def block_body(block: Block, root: pathlib.Path) -> str:
    """What `block` holds when it is up to date."""
    if block.kind == "params":
        specs: list[Param] = []
        for ref in block.refs:
            specs.extend(resolve(ref))
        return markdown_table(specs)
    if len(block.refs) != 1:
        raise DocError(f"launch-args takes one launch file, got {' '.join(block.refs)!r}")
    return launch_args_table(launch_args(root / block.refs[0]))


def render(text: str, root: str | pathlib.Path,
           body: Callable[[Block, pathlib.Path], str] = block_body) -> str:
    """`text` with every generated block made anew from the code.

    Raises:
        DocError: a marker that names nothing, or one without its partner.
    """
    out, last = [], 0
    for block in list(blocks(text)):
        out += [text[last:block.start], body(block, pathlib.Path(root))]
        last = block.end
    return "".join(out) + text[last:]


def documented(text: str) -> dict[str, tuple[Param, ...]]:
    """Every reference of `text`'s params blocks, with its specs."""
    return {ref: resolve(ref) for block in blocks(text) if block.kind == "params"
            for ref in block.refs}
