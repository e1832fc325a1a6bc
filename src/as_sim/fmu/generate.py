"""DevKitPlant.fmu's variables, generated from the plant's one parameter table.

  python generate.py OUT_DIR

writes into OUT_DIR (only the files whose content changed, so that the build
recompiles only what it must):

* ``config.h``: the model's identifier, token, value references and ModelData
  for the fmi_adapter FMU SDK;
* ``devkit_plant_parameters.h``: the parameter table of fmu/model.c (name,
  value reference, start value, range and the words of the range) and the
  copy of the FMU's parameters into plant.h's PlantParams;
* ``fmi2ModelDescription.xml`` and ``fmi3ModelDescription.xml``.

Where the facts come from, so that none is written twice: every field of
``as_sim.params.PlantParams`` (its default, unit, range and description) is
a parameter, the caster tuples one per caster (``caster_x_LF`` ...); the
fields of the C struct are those of ``as_sim.plant.CParams``, the ctypes
mirror of plant.h; ``seed`` and ``caster_angle`` are engine_sim_node's
(``as_sim.engine_sim.NODE_PARAMS``). A new plant parameter appears in the FMU
by itself. A field that is neither in CParams nor one of the run's own
(:data:`RUN_PARAMETERS`) stops the generator with its name: the FMU would
have no use for it.

Run by src/as_sim/CMakeLists.txt at configure time (``make build`` configures
every time) with the package sources on PYTHONPATH.
"""
from __future__ import annotations

import argparse
import dataclasses
import hashlib
import math
import os
import sys
import uuid
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

MODEL_IDENTIFIER = "DevKitPlant"
INT32_MAX = 2**31 - 1
# PlantParams fields that plant_run_init takes instead of plant.h's PlantParams.
RUN_PARAMETERS = ("sigma_rel", "tau_xi", "tau_I")
# engine_sim_node's parameters that the FMU has too: the start state of a run.
NODE_PARAMETERS = ("seed", "caster_angle")

# SI base-unit exponents of the units the variables use (kg, m, s, A); a unit
# not here is declared without a BaseUnit (its name alone).
BASE_UNITS = {
    "kg": {"kg": 1}, "m": {"m": 1}, "s": {"s": 1}, "A": {"A": 1}, "rad": {"rad": 1},
    "m/s": {"m": 1, "s": -1}, "m/s^2": {"m": 1, "s": -2}, "rad/s": {"rad": 1, "s": -1},
    "kg m^2": {"kg": 1, "m": 2}, "N": {"kg": 1, "m": 1, "s": -2},
    "N m": {"kg": 1, "m": 2, "s": -2}, "N m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "N m s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1}, "N m/A": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "N s": {"kg": 1, "m": 1, "s": -1}, "rpm": {"rad": 1, "s": -1},
}
# factor of a unit to its base units, where it is not 1
UNIT_FACTORS = {"rpm": 2.0 * math.pi / 60.0}


@dataclass
class Var:
    """One model variable of the FMU."""

    name: str
    kind: str            # "real" or "integer"
    causality: str       # "input", "output", "parameter"
    unit: str
    description: str
    start: float | int | None = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    allowed: str = ""
    target: str = ""     # C lvalue in PlantParams that takes it ("" for none)
    vr: int = 0


# The inputs: the engine driver's command, as engine_sim_node takes it on velDes.
INPUTS = [
    Var("v_cmd", "real", "input", "m/s", "commanded velocity v (twist.linear.x), through the "
        "PI engine driver", start=0.0),
    Var("w_cmd", "real", "input", "rad/s", "commanded yaw rate w, CCW positive "
        "(twist.angular.z)", start=0.0),
]

# The outputs, after each step; fmu/model.c computes each (VR_<name>), as
# as_sim.engine_sim reports them (EngineData, CasterTruth) and as_mil.mil
# records them. None depends directly on an input: a command acts in the
# next step.
CASTER_NAMES = ("LF", "RF", "LB", "RB")
SUPPORT_NAMES = ("L", "R", "LF", "RF", "LB", "RB")
OUTPUTS = [
    Var("n_L", "real", "output", "rpm", "left motor speed (EngineData speed_left)"),
    Var("n_R", "real", "output", "rpm", "right motor speed (EngineData speed_right)"),
    Var("I_L", "real", "output", "A", "left motor current of the controller, I = T_L/K_I "
        "(+ I_0 sign of the speed)"),
    Var("I_R", "real", "output", "A", "right motor current of the controller, I = T_R/K_I "
        "(+ I_0 sign of the speed)"),
    Var("I_rep_L", "real", "output", "A", "left motor current as the engine driver reports it: "
        "I_L through its low-pass tau_I (EngineData current_left)"),
    Var("I_rep_R", "real", "output", "A", "right motor current as the engine driver reports "
        "it: I_R through its low-pass tau_I (EngineData current_right)"),
    Var("T_L", "real", "output", "N m", "left wheel torque (EngineData torque_left)"),
    Var("T_R", "real", "output", "N m", "right wheel torque (EngineData torque_right)"),
    Var("v_meas", "real", "output", "m/s", "velocity v from the wheel speeds (§2.1)"),
    Var("w_meas", "real", "output", "rad/s", "yaw rate w from the wheel speeds (§2.1)"),
    Var("X", "real", "output", "m", "position of the AS frame in the world, x"),
    Var("Y", "real", "output", "m", "position of the AS frame in the world, y"),
    Var("theta", "real", "output", "rad", "heading of the AS frame in the world"),
    Var("v", "real", "output", "m/s", "true body velocity along x_AS (ground truth)"),
    Var("v_y", "real", "output", "m/s", "true lateral slip velocity (ground truth)"),
    Var("w", "real", "output", "rad/s", "true yaw rate (ground truth)"),
] + [Var(f"phi_{c}", "real", "output", "rad", f"caster angle {c} (0: trailing forward)")
     for c in CASTER_NAMES] + [
    Var("T_bore_sum", "real", "output", "N m", "sum of the four bore torques"),
] + [Var(f"T_bore_{c}", "real", "output", "N m", f"bore torque of caster {c}")
     for c in CASTER_NAMES] + [
    Var(f"F_N_{s}", "real", "output", "N", f"normal force {s}") for s in SUPPORT_NAMES] + [
    Var(f"mode_{c}", "integer", "output", "", f"caster {c}: -1, 0 (stuck), +1")
    for c in CASTER_NAMES]


def parameters() -> list[Var]:
    """Every parameter of the FMU, from PlantParams, CParams and NODE_PARAMS.

    Raises:
        SystemExit: a PlantParams field the FMU would not know what to do with.
    """
    from as_sim.engine_sim import NODE_PARAMS
    from as_sim.params import CASTERS, PlantParams, spec_of
    from as_sim.plant import CParams

    c_fields = {f[0] for f in CParams._fields_}
    out: list[Var] = []
    for f in dataclasses.fields(PlantParams):
        spec = spec_of(f)
        kind = f.metadata["spec"]["kind"]
        if f.name not in c_fields and f.name not in RUN_PARAMETERS:
            sys.exit(f"generate.py: PlantParams.{f.name} is neither a field of plant.h's "
                     f"PlantParams (as_sim.plant.CParams) nor one of {RUN_PARAMETERS}: "
                     "DevKitPlant.fmu would not use it")
        common = dict(unit=spec.unit, description=spec.doc, low=spec.low, high=spec.high,
                      low_open=spec.low_open, high_open=spec.high_open,
                      allowed="it must be " + spec.allowed())
        if kind is tuple:
            if CASTERS != CASTER_NAMES:
                sys.exit("generate.py: as_sim.params.CASTERS changed; update CASTER_NAMES")
            for i, caster in enumerate(CASTERS):
                out.append(Var(f"{f.name}_{caster}", "real", "parameter",
                               start=float(f.default[i]), target=f"p->{f.name}[{i}]",
                               **{**common, "description": f"{spec.doc}: {caster}"}))
            continue
        if kind not in (float, int, bool):
            sys.exit(f"generate.py: PlantParams.{f.name} is a {kind.__name__}; the FMU takes "
                     "numbers (Real) and integers (Integer) only")
        target = f"p->{f.name}" if f.name in c_fields else ""
        out.append(Var(f.name, "real" if kind is float else "integer", "parameter",
                       start=f.default if kind is not float else float(f.default),
                       target=target, **common))
    by_name = {spec.name: spec for spec in NODE_PARAMS}
    for name in NODE_PARAMETERS:
        spec = by_name[name]
        kind = "integer" if spec.kind is int else "real"
        allowed = "it must be " + spec.allowed()
        high = spec.high
        if kind == "integer" and high is None:  # an FMI Integer has 32 bits
            high = INT32_MAX
            allowed += f" and at most {INT32_MAX}"
        out.append(Var(name, kind, "parameter", spec.unit, spec.doc, start=spec.default,
                       low=spec.low, high=high, low_open=spec.low_open,
                       high_open=spec.high_open, allowed=allowed))
    return out


def variables() -> list[Var]:
    """All variables, with their value references (Real k: k; Integer k: 1000 + k)."""
    all_vars = INPUTS + OUTPUTS + parameters()
    reals = [v for v in all_vars if v.kind == "real"]
    integers = [v for v in all_vars if v.kind == "integer"]
    for k, v in enumerate(reals):
        v.vr = k
    for k, v in enumerate(integers):
        v.vr = 1000 + k
    return all_vars


# ------------------------------------------------------------------ C text
def c_number(value: float | int) -> str:
    """A C literal that is exactly `value` (repr round-trips a double)."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    text = repr(float(value))
    return text if any(ch in text for ch in ".en") else text + ".0"


def token(all_vars: list[Var]) -> str:
    """An instantiation token that changes whenever the variables do."""
    digest = hashlib.sha256(repr([(v.name, v.kind, v.causality, v.vr, v.start)
                                  for v in all_vars]).encode()).hexdigest()
    return "{" + str(uuid.UUID(digest[:32])) + "}"


def config_h(all_vars: list[Var], tok: str) -> str:
    """config.h for the FMU SDK."""
    reals = [v for v in all_vars if v.kind == "real"]
    integers = [v for v in all_vars if v.kind == "integer"]
    real_enum = ",\n    ".join(f"VR_{v.name} = {v.vr}" for v in reals)
    int_enum = ",\n    ".join(f"IVR_{v.name} = {v.vr - 1000}" for v in integers)
    return f"""/* Generated by src/as_sim/fmu/generate.py from as_sim.params.PlantParams: do not edit. */
#ifndef DEVKIT_PLANT_CONFIG_H
#define DEVKIT_PLANT_CONFIG_H
#include <stdbool.h>
#include <stdint.h>

#include "plant_run.h"

#define MODEL_IDENTIFIER "{MODEL_IDENTIFIER}"
#define INSTANTIATION_TOKEN "{tok}"

/* Real value references */
enum {{
    {real_enum}
}};
/* Integer variables: value reference 1000 + index */
enum {{
    {int_enum}
}};
#define N_REALS {len(reals)}
#define N_INTEGERS {len(integers)}
#define N_BOOLEANS 0
#define N_STATES 0

typedef struct {{
    double r[N_REALS];
    int32_t i[N_INTEGERS];
    bool b[1];
    bool started;       /* exit_initialization took the parameters */
    PlantParams p;      /* the parameters as plant.h takes them */
    PlantRun run;       /* the state, the noise generator, the step count */
}} ModelData;

#endif
"""


def parameters_h(all_vars: list[Var]) -> str:
    """devkit_plant_parameters.h: the table model.c checks and copies."""
    rows, copies = [], []
    for v in all_vars:
        if v.causality != "parameter":
            continue
        index = f"VR_{v.name}" if v.kind == "real" else f"IVR_{v.name}"
        value = f"d->r[{index}]" if v.kind == "real" else f"d->i[{index}]"
        low = c_number(v.low) if v.low is not None else "0.0"
        high = c_number(v.high) if v.high is not None else "0.0"
        rows.append(
            f'    {{"{v.name}", {int(v.kind == "integer")}, {index}, {c_number(v.start)}, '
            f'{int(v.low is not None)}, {low}, {int(v.low_open)}, '
            f'{int(v.high is not None)}, {high}, {int(v.high_open)}, {c_string(v.allowed)}}},')
        if v.target:
            copies.append(f"    {v.target} = {value};")
    return f"""/* Generated by src/as_sim/fmu/generate.py from as_sim.params.PlantParams: do not edit. */
#ifndef DEVKIT_PLANT_PARAMETERS_H
#define DEVKIT_PLANT_PARAMETERS_H
#include "config.h"

typedef struct {{
    const char *name;
    int integer;          /* an Integer variable (else Real) */
    int index;            /* into ModelData.i (Integer) or .r (Real) */
    double start;
    int has_low;
    double low;
    int low_open;
    int has_high;
    double high;
    int high_open;
    const char *allowed;  /* the range in words, as the Python side says it */
}} PlantParameter;

static const PlantParameter PLANT_PARAMETERS[] = {{
{chr(10).join(rows)}
}};
#define N_PLANT_PARAMETERS ((int)(sizeof PLANT_PARAMETERS / sizeof PLANT_PARAMETERS[0]))

/* The FMU's parameters into plant.h's PlantParams (as as_sim.plant.c_params). */
static void plant_params_from(const ModelData *d, PlantParams *p) {{
{chr(10).join(copies)}
}}

#endif
"""


def c_string(text: str) -> str:
    """`text` as a C string literal."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


# ----------------------------------------------------------------- the XML
def _attr(name: str, value: object) -> str:
    return f" {name}={quoteattr(str(value))}"


def _number(value: float | int) -> str:
    return c_number(value) if not isinstance(value, float) else repr(value)


def unit_definitions(all_vars: list[Var]) -> str:
    """The UnitDefinitions element (shared by the two FMI versions)."""
    units = sorted({v.unit for v in all_vars if v.unit})
    lines = ["  <UnitDefinitions>"]
    for unit in units:
        base = BASE_UNITS.get(unit)
        if base is None:
            lines.append(f"    <Unit{_attr('name', unit)}/>")
            continue
        attrs = "".join(_attr(k, e) for k, e in base.items())
        if unit in UNIT_FACTORS:
            attrs += _attr("factor", repr(UNIT_FACTORS[unit]))
        lines.append(f"    <Unit{_attr('name', unit)}><BaseUnit{attrs}/></Unit>")
    lines.append("  </UnitDefinitions>")
    return "\n".join(lines)


def _range_attrs(v: Var) -> str:
    attrs = ""
    if v.low is not None:
        attrs += _attr("min", _number(v.low if v.kind == "real" else int(v.low)))
    if v.high is not None:
        attrs += _attr("max", _number(v.high if v.kind == "real" else int(v.high)))
    return attrs


def _description(v: Var) -> str:
    if v.causality != "parameter":
        return v.description
    return f"{v.description}; {v.allowed}"


def _units_experiment_variables(all_vars: list[Var], step: float, rows: list[str]) -> str:
    """The middle of a model description: units, default experiment, variables."""
    return "\n".join([unit_definitions(all_vars),
                      f'  <DefaultExperiment startTime="0" stepSize="{step!r}"/>',
                      "  <ModelVariables>", *rows, "  </ModelVariables>"])


def _xml_head(version: str, token_attr: str) -> str:
    """The model description's first lines, up to its last common root attribute."""
    return "\n".join([
        '<?xml version="1.0" encoding="UTF-8"?>',
        "<!-- Generated by src/as_sim/fmu/generate.py from as_sim.params.PlantParams: "
        "do not edit. -->",
        "<fmiModelDescription",
        f'  fmiVersion="{version}"',
        f'  modelName="{MODEL_IDENTIFIER}"',
        f"  {token_attr}",
        '  description="The ActiveShuttle DevKit: body, driven wheels with PI engine driver, '
        "casters with bore friction (as_sim.Plant's C step)\"",
        '  generationTool="fmi_adapter fmu_sdk, as_sim/fmu/generate.py"',
        '  variableNamingConvention="flat"'])


# The C files an importer compiles to rebuild the FMU from its sources/ (FMI 2.0
# lists them in the model description).
SOURCE_FILES = ("instance.c", "{wrapper}", "model.c", "plant.c", "plant_run.c")


def fmi2_xml(all_vars: list[Var], tok: str, step: float) -> str:
    """modelDescription.xml for FMI 2.0."""
    files = "\n".join(f'      <File name="{name.format(wrapper="fmi2_wrapper.c")}"/>'
                      for name in SOURCE_FILES)
    rows = []
    for k, v in enumerate(all_vars, start=1):
        element = "Real" if v.kind == "real" else "Integer"
        if v.causality == "parameter":
            head = ' causality="parameter" variability="fixed" initial="exact"'
            body = f"<{element}{_attr('start', _number(v.start))}"  # type: ignore[arg-type]
            body += (_attr("unit", v.unit) if v.unit and v.kind == "real" else "")
            body += _range_attrs(v) + "/>"
        elif v.causality == "input":
            head = ' causality="input" variability="continuous"'
            body = f"<Real{_attr('start', _number(v.start))}{_attr('unit', v.unit)}/>"  # type: ignore[arg-type]
        else:
            variability = "continuous" if v.kind == "real" else "discrete"
            head = f' causality="output" variability="{variability}" initial="calculated"'
            body = f"<{element}" + (_attr("unit", v.unit) if v.unit else "") + "/>"
        rows.append(f'    <!-- {k} --><ScalarVariable{_attr("name", v.name)} '
                    f'valueReference="{v.vr}"{head}{_attr("description", _description(v))}>'
                    f"\n      {body}</ScalarVariable>")
    outputs = [k for k, v in enumerate(all_vars, start=1) if v.causality == "output"]
    out_rows = "\n".join(f'      <Unknown index="{k}" dependencies=""/>' for k in outputs)
    init_rows = "\n".join(f'      <Unknown index="{k}"/>' for k in outputs)
    return f"""{_xml_head("2.0", f'guid="{tok}"')}
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true">
    <SourceFiles>
{files}
    </SourceFiles>
  </CoSimulation>
{_units_experiment_variables(all_vars, step, rows)}
  <ModelStructure>
    <Outputs>
{out_rows}
    </Outputs>
    <InitialUnknowns>
{init_rows}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def fmi3_xml(all_vars: list[Var], tok: str, step: float) -> str:
    """modelDescription.xml for FMI 3.0."""
    rows = ['    <Float64 name="time" valueReference="999" causality="independent" '
            'variability="continuous" unit="s" description="simulation time"/>']
    for v in all_vars:
        element = "Float64" if v.kind == "real" else "Int32"
        attrs = _attr("name", v.name) + f' valueReference="{v.vr}"'
        if v.causality == "parameter":
            attrs += ' causality="parameter" variability="fixed" initial="exact"'
            attrs += _attr("start", _number(v.start))  # type: ignore[arg-type]
            attrs += _range_attrs(v)
        elif v.causality == "input":
            attrs += ' causality="input" variability="continuous"'
            attrs += _attr("start", _number(v.start))  # type: ignore[arg-type]
        else:
            variability = "continuous" if v.kind == "real" else "discrete"
            attrs += f' causality="output" variability="{variability}" initial="calculated"'
        if v.unit and v.kind == "real":
            attrs += _attr("unit", v.unit)
        attrs += _attr("description", _description(v))
        rows.append(f"    <{element}{attrs}/>")
    outputs = [v for v in all_vars if v.causality == "output"]
    structure = "\n".join(f'    <Output valueReference="{v.vr}" dependencies=""/>'
                          for v in outputs)
    structure += "\n" + "\n".join(f'    <InitialUnknown valueReference="{v.vr}"/>'
                                  for v in outputs)
    return f"""{_xml_head("3.0", f'instantiationToken="{tok}"')}>
  <CoSimulation
    modelIdentifier="{MODEL_IDENTIFIER}"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>
{_units_experiment_variables(all_vars, step, rows)}
  <ModelStructure>
{structure}
  </ModelStructure>
</fmiModelDescription>
"""


def write_if_changed(path: str, text: str) -> None:
    """Write `text` to `path` unless it holds that already (no needless rebuild)."""
    try:
        with open(path, encoding="utf-8") as f:
            if f.read() == text:
                return
    except OSError:
        pass
    with open(path, "w", encoding="utf-8") as f:
        f.write(text)


def main(argv: list[str] | None = None) -> int:
    """Write the generated files into the folder given; 0 on success."""
    parser = argparse.ArgumentParser(prog="generate.py", description=__doc__.split("\n")[0])
    parser.add_argument("out_dir")
    args = parser.parse_args(argv)
    from as_sim.params import PlantParams
    all_vars = variables()
    tok = token(all_vars)
    step = PlantParams().h
    os.makedirs(args.out_dir, exist_ok=True)
    for name, text in (("config.h", config_h(all_vars, tok)),
                       ("devkit_plant_parameters.h", parameters_h(all_vars)),
                       ("fmi2ModelDescription.xml", fmi2_xml(all_vars, tok, step)),
                       ("fmi3ModelDescription.xml", fmi3_xml(all_vars, tok, step))):
        write_if_changed(os.path.join(args.out_dir, name), text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
