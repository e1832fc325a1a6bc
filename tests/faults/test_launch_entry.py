"""The launch's and the nodes' entry points at their edges: a second launch
on a master that runs one, Ctrl-C while things start, a launch-prefix whose
program is missing."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import pytest
from faultrun import PY, ROOT, DevKitRun, case, case_table_fixture, master_fixture, no_traceback  # noqa: F401 (pytest fixtures)

from rosharness import Node, wait_for

LOAD_BOUND = 30.0   # s: a refused launch ends well within this


def test_a_launch_whose_nodes_run_already_is_refused_naming_them(tmp_path, master):
    import rosgraph
    other = ["rostopic", "pub", "/other", "std_msgs/Empty", "-r", "1", "__name:=engine_sim"]
    with Node(master, other):
        graph = rosgraph.Master("/fault_test", master_uri=master.uri)
        wait_for(lambda: _registered(graph, "/engine_sim"), 20.0, 0.1, "the other engine_sim")
        run = DevKitRun(tmp_path, "path_filter:=false", port=master.port)
        try:
            with case("a second launch on the same master", run.shown):
                status = run.finish(LOAD_BOUND)
                out = run.output()
                no_traceback(out, "run_launch")
                assert status == 1, out[-1500:]
                assert "/engine_sim (pid" in out and "already running" in out, out[-1500:]
                assert "started with pid" not in out, "nodes were started"
                assert not run.bag_dir.exists(), "the check ran: the launch was loaded"
        finally:
            run.close()


def _registered(graph, name: str) -> bool:
    try:
        graph.lookupNode(name)
        return True
    except Exception:
        return False


def test_a_missing_launch_prefix_program_is_shown_with_its_command(tmp_path):
    launch = tmp_path / "prefix.launch"
    launch.write_text('<launch><node name="talker" pkg="rostopic" type="rostopic" '
                      'args="pub /x std_msgs/Empty" launch-prefix="no_such_terminal -e" '
                      'required="true"/></launch>')
    run = DevKitRun(tmp_path, launch=str(launch))
    try:
        with case("a launch-prefix program that is missing", run.shown):
            status = run.finish(LOAD_BOUND)
            out = run.output()
            assert status == 1, out[-1500:]
            verdict = out[out.index("run_launch:"):]
            assert "No such file or directory" in verdict and \
                "no_such_terminal -e" in verdict, verdict[:1500]
    finally:
        run.close()


# A SIGINT that lands while the interpreter itself starts (importing its site
# module, before the first line of any script runs) makes CPython print
# "Fatal Python error: init_import_site" with a traceback of <frozen site>:
# no code of ours has run yet that could catch it. Known and left (launch/README.md).
INTERPRETER_START = "Fatal Python error: init_import_site"


def interpreter_start_left_out(text: str) -> str:
    """`text` without CPython's own start-up failure (see INTERPRETER_START)."""
    out: list[str] = []
    for block in text.split(INTERPRETER_START):
        if out and "<frozen site>" in block and "KeyboardInterrupt" in block:
            block = block.split("KeyboardInterrupt", 1)[1]
        out.append(block)
    return "".join(out)


def our_tracebacks(text: str) -> list[str]:
    """The tracebacks in `text` with a frame in this repository (the system's
    own scripts that roslaunch runs, rosversion and rosmaster, are not ours)."""
    text = interpreter_start_left_out(text)
    return [block for block in text.split("Traceback (most recent call last)")[1:]
            if str(ROOT) in block.split("\n\n")[0] or "devkit_check" in block]


@pytest.mark.parametrize("delay", [0.3, 0.8, 1.5, 2.5])
def test_ctrl_c_while_the_launch_starts_is_status_130_without_traceback(delay, tmp_path):
    run = DevKitRun(tmp_path)
    try:
        with case(f"Ctrl-C {delay} s into run_launch", run.shown):
            time.sleep(delay)
            os.killpg(run.process.pid, signal.SIGINT)
            status = run.finish(LOAD_BOUND)
            out = run.output()
            assert status == 130, out[-1500:]
            assert not our_tracebacks(out), out[-2500:]
            assert "Fatal Python error" not in out, out[-2500:]
    finally:
        run.close()


ENTRY_POINTS = [["rosrun", "as_sim", "engine_sim_node"], ["rosrun", "as_sim", "manual_input_node"],
                ["rosrun", "as_mil", "mil", "--help"], [PY, str(ROOT / "launch/devkit_check.py"),
                                                        "--help"]]


@pytest.mark.parametrize("delay", [0.2, 0.5, 0.7, 0.9])
@pytest.mark.parametrize("command", ENTRY_POINTS, ids=lambda c: c[2] if c[0] == "rosrun" else
                         os.path.basename(c[1]))
def test_ctrl_c_while_an_entry_point_imports_ends_it_quietly(command, delay, master):
    process = subprocess.Popen(command, env=master.child_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        with case(f"Ctrl-C {delay} s into {' '.join(command[:3])}", " ".join(command)):
            time.sleep(delay)
            os.killpg(process.pid, signal.SIGINT)
            out, _ = process.communicate(timeout=20)
            no_traceback(interpreter_start_left_out(out), " ".join(command))
            # CPython's own start-up, interrupted (INTERPRETER_START), exits 1
            # by itself: on a loaded machine the delay can land there
            ended = (0, 130, -signal.SIGINT) + ((1,) if INTERPRETER_START in out else ())
            assert process.returncode in ended, \
                f"exit status {process.returncode}\n{out[-1500:]}"
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()

