"""DevKitMiL.fmu: the DevKit's model-in-the-loop as one FMU, from its SSD.

  python make_container.py SSD OUT.fmu [--share DIR ...] [--profiles DIR]

reads the system (config/devkit_system.ssd: PathFilter.fmu into
DevKitPlant.fmu), checks it the way fmi_adapter_node runs it (an FMISystem is
built from it: names, kinds, types, no algebraic loop), and packs it as an
FMI 3.0 co-simulation FMU with fmpy's FMU container: the two FMUs inside,
the connections between them, and the system's connectors as the
container's variables (the command in, the parameters that set a run up,
what the engine driver and the ground truth report out). Any FMI 3.0
importer runs it, ``fmpy simulate`` among them; with --profiles, the
scenarios' command profiles are written there as its input files
(as_mil.outputs.write_profile_csv), one CSV per scenario.

fmpy's container steps its FMUs in lockstep at the system's step and moves
the connections' values before each step, as FMISystem does for a chain
with feedthrough: a run of the container is the run of `as_mil mil
--filter fmu` (tests/as_mil/test_devkit_system.py). Run by
src/as_sim/CMakeLists.txt after both FMUs are built; package:// sources
resolve in the --share folders first (the build's devel space).
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path

# the container's types: FMI 3.0 names for the components' FMI 2.0 ones
FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32"}


def resolver(shares: list[str]):
    """package://<pkg>/<path> in the given share folders first, then in the workspaces."""
    from fmi_adapter.system_description import find_in_package_share, resolve_source

    def find(package: str, relative: str) -> str | None:
        for share in shares:
            candidate = os.path.join(share, package, relative)
            if os.path.isfile(candidate):
                return candidate
        return find_in_package_share(package, relative)
    return lambda source, base: resolve_source(source, base, find)


def configuration(description, step: float):
    """fmpy's container configuration of `description`."""
    import attrs
    from fmpy import read_model_description
    from fmpy.container_fmu import Configuration
    from fmpy.container_fmu.config import Component, Connection
    from fmpy.model_description import (
        CoSimulation,
        DefaultExperiment,
        ModelDescription,
        ModelVariable,
        Unknown,
    )

    components, variables = {}, {}
    for c in description.components:
        md = read_model_description(c.path)
        components[c.name] = Component(c.name, Path(c.path), md)
        variables[c.name] = {v.name: v for v in md.modelVariables}

    def as_fmi3(v):
        return attrs.evolve(v, type=FMI3_TYPE.get(v.type, v.type))

    connections = [Connection(components[conn.source[0]],
                              [as_fmi3(variables[conn.source[0]][conn.source[1]])],
                              components[conn.target[0]],
                              [as_fmi3(variables[conn.target[0]][conn.target[1]])])
                   for conn in description.connections]
    experiment = DefaultExperiment(startTime="0", stepSize=repr(step))
    if description.stop_time is not None:
        experiment.stopTime = repr(description.stop_time)
    md = ModelDescription(
        fmiVersion="3.0", modelName=description.name,
        instantiationToken="{" + str(uuid.uuid5(uuid.NAMESPACE_URL,
                                                f"devkit:{description.name}")) + "}",
        description=f"{description.name}: the FMUs of {os.path.basename(description.origin)} "
                    "in an fmpy FMU container",
        generationTool="as_mil/fmu/make_container.py (fmpy container_fmu)",
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=step),
        defaultExperiment=experiment)
    # the independent variable first: the container counts its variables from 1
    md.modelVariables.append(ModelVariable(name="time", type="Float64", causality="independent",
                                           variability="continuous", description="time"))
    mappings = {}
    units = {}
    for connector in description.connectors:
        inner = variables[connector.component][connector.variable]
        causality = inner.causality
        v = ModelVariable(name=connector.name, type=FMI3_TYPE.get(inner.type, inner.type),
                          causality=causality, variability=inner.variability,
                          description=f"{connector.component}.{connector.variable}: "
                                      f"{inner.description or ''}".rstrip(": "))
        if causality in ("input", "parameter"):
            v.start = inner.start
            v.initial = "exact" if causality == "parameter" else None
        if inner.unit and v.type == "Float64":
            v.unit = inner.unit
            units[inner.unit] = next(u for u in components[connector.component]
                                     .modelDescription.unitDefinitions if u.name == inner.unit)
        md.modelVariables.append(v)
        mappings[v] = [(components[connector.component], inner)]
        if causality == "output":
            md.outputs.append(Unknown(variable=v))
            md.initialUnknowns.append(Unknown(variable=v))
    md.unitDefinitions = list(units.values())
    return Configuration(parallelDoStep=False, modelDescription=md,
                         components=list(components.values()), connections=connections,
                         variableMappings=mappings)


def pack(config, out: str) -> None:
    """The container FMU at `out`, written atomically."""
    from fmpy.container_fmu.cli import create_container_fmu
    folder = tempfile.mkdtemp(prefix="devkit_container_")
    try:
        raw = os.path.join(folder, "raw.fmu")
        os.makedirs(os.path.join(folder, "unzipped"))  # fmpy removes it first
        create_container_fmu(config, Path(folder) / "unzipped", Path(raw))
        # fmpy zips its unpacking folder while it writes the archive into it:
        # that half-written Container.zip is no part of the FMU
        part = out + ".part"
        with zipfile.ZipFile(raw) as src, zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                if item.filename != "Container.zip":
                    dst.writestr(item, src.read(item))
        os.replace(part, out)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    """Build the container (and the profiles); 0 on success, 1 with one line on a failure."""
    parser = argparse.ArgumentParser(prog="make_container.py", description=__doc__.split("\n")[0])
    parser.add_argument("ssd")
    parser.add_argument("out")
    parser.add_argument("--share", action="append", default=[],
                        help="a share folder that package:// sources are looked up in first")
    parser.add_argument("--profiles", help="write the scenarios' input files into this folder")
    args = parser.parse_args(argv)
    from fmi_adapter import FMIAdapterError
    from fmi_adapter.system import FMISystem
    from fmi_adapter.system_description import read_ssd
    try:
        description = read_ssd(args.ssd, resolver(args.share))
        with FMISystem(description) as system:  # checked as a node would run it
            step = system.get_step_size().to_sec()
        os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
        pack(configuration(description, step), args.out)
    except FMIAdapterError as error:
        print(f"make_container.py: {error}", file=sys.stderr)
        return 1
    if args.profiles:
        from as_core.profiles import SCENARIOS, scenario
        from as_mil.outputs import write_profile_csv
        os.makedirs(args.profiles, exist_ok=True)
        for name in SCENARIOS:
            write_profile_csv(scenario(name), os.path.join(args.profiles, f"{name}.csv"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
