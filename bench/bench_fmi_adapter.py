"""FMI-Adapter throughput against a plain fmpy loop, and the node's CPU share.

1. Steps per second with one interpolated input and one output read per
   step on the trivial TransportDelay FMU: FMIAdapter.do_steps_until against
   fmpy's FMU2Slave doing setReal, doStep, getReal, in the same run.
2. CPU share of one core used by fmi_adapter_node at a 1 ms step with a
   100 Hz update period, from /proc over 10 s.
"""
from __future__ import annotations

import pathlib
import shutil
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
FMU = str(ROOT / "devel/share/fmi_adapter/fmus/fmi2/TransportDelay.fmu")
H = 0.001


def adapter_steps_per_second(n: int) -> float:
    """Steps per second of FMIAdapter, one step per do_steps_until, one output read each."""
    from fmi_adapter import FMIAdapter
    with FMIAdapter(FMU, H) as a:
        a.set_initial_value("d", 0.0)
        a.exit_initialization_mode(0.0)
        for k in range(0, n + 100, 10):           # a trajectory: a sample every 10 ms
            a.set_input_value("x", k * H, float(k % 7))
        total = 0.0
        started = time.perf_counter()
        for k in range(1, n + 1):
            a.do_steps_until(k * H)
            total += a.get_output_value("y")
        return n / (time.perf_counter() - started)


def fmpy_steps_per_second(n: int) -> float:
    """Steps per second of fmpy's FMU2Slave doing the same work by hand."""
    import fmpy
    from fmpy.fmi2 import FMU2Slave
    md = fmpy.read_model_description(FMU)
    unzip = fmpy.extract(FMU)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plain")
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["d"]], [0.0])
        fmu.exitInitializationMode()
        x, y = [vr["x"]], [vr["y"]]
        total = 0.0
        started = time.perf_counter()
        for k in range(n):
            fmu.setReal(x, [float(k % 7)])   # the same work: one input, one output
            fmu.doStep(currentCommunicationPoint=k * H, communicationStepSize=H)
            total += fmu.getReal(y)[0]
        return n / (time.perf_counter() - started)
    finally:
        fmu.terminate()
        fmu.freeInstance()
        shutil.rmtree(unzip, ignore_errors=True)


def node_cpu_share(seconds: float) -> float:
    """CPU share of one core used by fmi_adapter_node over `seconds`."""
    from procstat import node_cpu_share as share
    return share([str(ROOT / "devel/lib/fmi_adapter/fmi_adapter_node"), f"_fmu_path:={FMU}",
                  "_step_size:=0.001", "_update_period:=0.01", "__name:=bench_node"], seconds)


def run(quick: bool = False) -> dict:
    """The benchmark's figures (bench/run.py calls it)."""
    n = 20_000 if quick else 200_000
    # the ratio is what matters: best of five each, the two interleaved so that
    # a neighbour's load on the machine hits both alike
    adapter = plain = 0.0
    for _ in range(5):
        adapter = max(adapter, adapter_steps_per_second(n))
        plain = max(plain, fmpy_steps_per_second(n))
    share = node_cpu_share(3.0 if quick else 10.0)
    return {
        "fmu": "TransportDelay (FMI 2.0 CS), 1 ms step",
        "steps": n,
        "adapter_steps_per_s": round(adapter),
        "plain_fmpy_steps_per_s": round(plain),
        "adapter_us_per_step": round(1e6 / adapter, 3),
        "plain_fmpy_us_per_step": round(1e6 / plain, 3),
        "adapter_over_fmpy_speed_ratio": round(adapter / plain, 3),
        "node_cpu_share_of_one_core_1ms_step_100Hz": round(share, 4),
    }
