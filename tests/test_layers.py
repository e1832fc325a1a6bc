"""The layers of the stack, held to its imports (scripts/layout.py reads them):
each package imports only the packages below it, so that the layout shows
the architecture and a package can be taken on its own with what it needs."""
from __future__ import annotations

import importlib.util
from pathlib import Path

from conftest import ROOT

# Each package and what it may import. The ground floor (node_kit: what
# every node and tool shares; as_core: the DevKit's kinematics and
# profiles) imports nothing of the stack; fmi_adapter, like Bosch's, nothing
# of the DevKit; the vehicle (as_sim) no filter; MiL, the study and the
# calibration (as_mil) sit on top.
ALLOWED = {
    "node_kit": set(),
    "as_core": set(),
    "fmi_adapter": {"node_kit"},
    "path_filter": {"node_kit", "as_core", "fmi_adapter"},
    "as_sim": {"node_kit", "as_core", "fmi_adapter"},
    "devkit_analysis": {"node_kit", "as_core", "as_sim"},
    "as_mil": {"node_kit", "as_core", "fmi_adapter", "path_filter", "as_sim", "devkit_analysis"},
}


def _layout():
    spec = importlib.util.spec_from_file_location("layout", ROOT / "scripts/layout.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_package_has_its_layer():
    assert set(_layout().packages(ROOT)) == set(ALLOWED)


def test_each_package_imports_only_the_layers_below_it():
    wrong = {f"{package} -> {other}": files
             for package, edges in _layout().arrows(ROOT).items()
             for other, files in edges.items() if other not in ALLOWED[package]}
    assert not wrong, wrong


def test_the_reader_sees_an_import_anywhere_in_a_module(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("import os\nfrom a.b import c\ndef f():\n    import b\n"
                      "    from .x import y\n")
    assert _layout().imported_packages(Path(module), {"a", "b", "x", "os"}) == {"a", "b", "os"}
