"""The READMEs against the code (node_kit.doc, scripts/docs.py), without ROS.

A README's parameter and launch-argument tables are generated from the
code's Param specs and the launch files' <arg doc=...>: one home. These
tests fail when a table differs from the code (run scripts/docs.py --write),
when a node's parameters or a launch file's arguments are in no README, and
when a README names a command, a module or a file that is not there.
"""
from __future__ import annotations

import ast
import importlib
import importlib.util
import pathlib
import re

import pytest

from conftest import ROOT
from node_kit import doc
from node_kit.params import Param

_spec = importlib.util.spec_from_file_location("docs_script", ROOT / "scripts" / "docs.py")
assert _spec and _spec.loader
docs_script = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(docs_script)

MARKDOWN = docs_script.markdown_files()
PACKAGES = sorted(p.parent.name for p in (ROOT / "src").glob("*/package.xml"))


def text_of(path: pathlib.Path) -> str:
    return path.read_text(encoding="utf-8")


def name(path: pathlib.Path) -> str:
    return str(path.relative_to(ROOT))


# ------------------------------------------------------------------ the generator
def test_a_table_states_each_parameter_with_its_default_unit_range_and_meaning():
    specs = [Param("rate", 100.0, float, "Hz", 0.0, 1000.0, low_open=True, doc="command rate"),
             Param("seed", 1, int, "", 0, 10, doc="noise seed"),
             Param("enabled", True, bool, doc="false: pass | through"),
             Param("mode", "profile", str, choices=("profile", "joystick")),
             Param("fmu_path", None, str, doc="the FMU"),
             Param("frame_id", "", str)]
    assert doc.markdown_table(specs).splitlines() == [
        "| parameter | default | allowed | meaning |",
        "| --- | --- | --- | --- |",
        "| `~rate` | 100 Hz | a number in (0, 1000] Hz | command rate |",
        "| `~seed` | 1 | an integer in [0, 10] | noise seed |",
        "| `~enabled` | true | true or false | false: pass \\| through |",
        "| `~mode` | `profile` | one of 'profile', 'joystick' |  |",
        "| `~fmu_path` | unset | a string | the FMU |",
        '| `~frame_id` | `""` | a string |  |']


def test_render_rewrites_the_blocks_and_nothing_else(tmp_path, monkeypatch):
    launch = tmp_path / "x.launch"
    launch.write_text('<launch><arg name="mass" default="200" doc="kg"/>'
                      '<arg name="tag" value="$(arg mass)"/><arg name="bag"/></launch>')
    text = ("# a node\n\nkept\n<!-- params: node_kit.doc:PROBE -->\nstale\n<!-- /params -->\n"
            "between\n<!-- launch-args: x.launch -->\n<!-- /launch-args -->\nend\n")
    monkeypatch.setattr(doc, "PROBE", (Param("rate", 10.0, float, "Hz", doc="how often"),),
                        raising=False)
    new = doc.render(text, tmp_path)
    assert new == (
        "# a node\n\nkept\n<!-- params: node_kit.doc:PROBE -->\n"
        "| parameter | default | allowed | meaning |\n| --- | --- | --- | --- |\n"
        "| `~rate` | 10 Hz | a number (in Hz) | how often |\n<!-- /params -->\n"
        "between\n<!-- launch-args: x.launch -->\n"
        "| argument | default | meaning |\n| --- | --- | --- |\n"
        "| `mass` | `200` | kg |\n| `bag` | required |  |\n<!-- /launch-args -->\nend\n")


@pytest.mark.parametrize(("text", "message"), [
    ("<!-- params: node_kit.nosuch:PARAMS -->\n<!-- /params -->",
     "cannot import node_kit.nosuch"),
    ("<!-- params: node_kit.doc:NOSUCH -->\n<!-- /params -->",
     "node_kit.doc has no NOSUCH (did the name move?)"),
    ("<!-- params: node_kit.doc:BLOCK -->\n<!-- /params -->", "is not a Param spec"),
    ("<!-- params: PARAMS -->\n<!-- /params -->", "give MODULE:NAME"),
    ("<!-- params: node_kit.doc:BLOCK -->\nno end", "has no partner"),
    ("text\n<!-- /launch-args -->", "at line 2 has no partner"),
])
def test_a_marker_that_names_nothing_is_refused_naming_it(text, message, tmp_path):
    with pytest.raises(doc.DocError, match=re.escape(message)):
        doc.render(text, tmp_path)


# ------------------------------------------------------------------ the READMEs
@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_generated_tables_are_the_codes(path):
    text = text_of(path)
    assert doc.render(text, ROOT) == text, \
        f"{name(path)} differs from the code: run scripts/docs.py --write"


def test_every_package_has_a_readme_and_the_root_readme_links_it():
    root = text_of(ROOT / "README.md")
    for package in PACKAGES:
        assert (ROOT / "src" / package / "README.md").is_file(), package
        assert f"(src/{package}/README.md)" in root, package


def declared_params() -> dict[str, set[str]]:
    """module:NAME -> the parameter names, of every module-level name the code
    assigns Param specs to (``PARAMS = (Param(...), ...)``), by package."""
    found: dict[str, set[str]] = {}
    for path in sorted((ROOT / "src").glob("*/src/**/*.py")):
        package_src = ROOT / "src" / path.relative_to(ROOT / "src").parts[0] / "src"
        module = ".".join(path.relative_to(package_src).with_suffix("").parts)
        module = module.removesuffix(".__init__")
        if module in ("node_kit.params", "node_kit.doc"):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            targets = (node.targets if isinstance(node, ast.Assign)
                       else [node.target] if isinstance(node, ast.AnnAssign) and node.value
                       else [])
            value = getattr(node, "value", None)
            calls = value is not None and any(
                isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "Param"
                for n in ast.walk(value))
            for target in targets:
                if calls and isinstance(target, ast.Name):
                    ref = f"{module}:{target.id}"
                    found[ref] = {spec.name for spec in doc.resolve(ref)}
    return found


def test_every_nodes_parameters_are_in_its_packages_readme():
    declared = declared_params()
    assert {"fmi_adapter.node:PARAMS", "path_filter.runner:NODE_PARAMS",
            "as_sim.manual_input_node:PARAMS"} <= set(declared), "the discovery found too little"
    for ref, names in declared.items():
        package = ref.split(".")[0]
        readme = ROOT / "src" / package / "README.md"
        tables = doc.documented(text_of(readme)) if readme.is_file() else {}
        shown = {spec.name for specs in tables.values() for spec in specs}
        assert names <= shown, (f"{ref}: {sorted(names - shown)} in no parameter table of "
                                f"src/{package}/README.md (<!-- params: {ref} -->)")


def test_every_parameter_engine_sim_node_knows_is_in_as_sims_readme():
    # its own specs and every plant parameter (the list-valued ones in words)
    from as_sim.engine_sim import TUPLE_PARAMS, known_param_names
    text = text_of(ROOT / "src/as_sim/README.md")
    shown = {spec.name for specs in doc.documented(text).values() for spec in specs}
    assert set(known_param_names()) - set(TUPLE_PARAMS) <= shown
    assert all(f"`{name}`" in text for name in TUPLE_PARAMS)


def test_every_launch_files_arguments_are_in_a_readme():
    shown = {ref for path in MARKDOWN for block in doc.blocks(text_of(path))
             if block.kind == "launch-args" for ref in block.refs}
    launches = {name(p) for p in sorted(ROOT.glob("launch/*.launch"))
                + sorted(ROOT.glob("src/*/launch/*.launch"))}
    assert launches <= shown, f"no <!-- launch-args: ... --> table for {sorted(launches - shown)}"
    for ref in shown:
        for arg in doc.launch_args(ROOT / ref):
            assert arg.doc, f"{ref}: <arg name={arg.name!r}> has no doc= (the table's home)"


def test_the_lockstep_run_parameters_and_topics_are_documented():
    from node_kit import lockstep_ros
    text = text_of(ROOT / "src/node_kit/README.md")
    for constant in ("PARTICIPANTS_PARAM", "PATIENCE_PARAM", "START_PATIENCE_PARAM",
                     "REPORTS_TOPIC", "END_TOPIC"):
        assert f"`{getattr(lockstep_ros, constant)}`" in text, constant
    assert f"{lockstep_ros.PATIENCE:g} s" in text and f"{lockstep_ros.START_PATIENCE:g} s" in text


# ------------------------------------------------------------------ what they name
LINK = re.compile(r"\]\(([^)#\s]+)(#[^)]*)?\)")


@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_links_point_at_files_of_the_repository(path):
    for target, _ in LINK.findall(text_of(path)):
        assert "://" not in target, f"{name(path)} links outside the repository: {target}"
        assert (path.parent / target).exists(), f"{name(path)}: {target} is not there"


# a path of the repository named in a README's text or its examples (not a
# pattern: no braces, stars or placeholders)
REPO_PATH = re.compile(r"(?<![\w/.$-])(?:\$PWD/)?((?:src|launch|scripts|docs|bags/reference)/"
                       r"[\w./-]*[\w/])")


@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_paths_they_name_are_there(path):
    for found in REPO_PATH.finditer(text_of(path)):
        target, after = found[1], text_of(path)[found.end():found.end() + 1]
        if after in "{<*":
            continue
        assert (ROOT / target).exists(), f"{name(path)} names {target}, which is not there"


def code_blocks(text: str, language: str = "") -> list[str]:
    return re.findall(rf"```{language}[^\n]*\n(.*?)```", text, re.DOTALL)


@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_rosrun_commands_name_nodes_of_the_package(path):
    # (the pattern starts with \b: a string that starts with "rosrun " marks a test ros)
    for package, node in re.findall(r"\brosrun (\w+) (\w+)", text_of(path)):
        if package in PACKAGES:
            assert (ROOT / "src" / package / "nodes" / node).is_file(), \
                f"{name(path)}: rosrun {package} {node}: no such node script"


@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_python_examples_import_what_is_there(path):
    for block in code_blocks(text_of(path), "python"):
        for node in ast.walk(ast.parse(block)):
            if isinstance(node, ast.ImportFrom) and node.module:
                module = importlib.import_module(node.module)
                for alias in node.names:
                    assert hasattr(module, alias.name), \
                        f"{name(path)}: {node.module} has no {alias.name}"
            elif isinstance(node, ast.Import):
                for alias in node.names:
                    importlib.import_module(alias.name)


@pytest.mark.parametrize("path", MARKDOWN, ids=name)
def test_the_python_modules_run_with_m_are_there(path):
    for module in re.findall(r"python -m ((?:as_|devkit_|node_kit|path_filter|fmi_adapter)"
                             r"[\w.]*)", text_of(path)):
        assert importlib.util.find_spec(module) is not None, \
            f"{name(path)}: python -m {module}: no such module"
