"""catkin_make and catkin_make install, as a ROS user runs them (README.md,
"Quick start"), into a workspace of their own under a temporary
folder: the install space holds the FMUs, add_fmu() works from it for a
package that depends on fmi_adapter, and the nodes run from it."""
from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from conftest import ROOT

pytestmark = pytest.mark.slow

VENV_PYTHON = ROOT / ".venv" / "bin" / "python"
FMUS = ["path_filter/PathFilter.fmu", "as_sim/DevKitPlant.fmu", "as_sim/fmi3/DevKitPlant.fmu"] + [
    f"fmi_adapter/fmus/fmi{version}/{name}.fmu"
    for version in (2, 3) for name in ("TransportDelay", "DampedPendulum")]


def clean_env() -> dict[str, str]:
    """A shell as a new terminal has it: none of the test session's ROS
    workspace (devel/) on any path, so that only what is sourced counts."""
    keep = ("HOME", "LANG", "LC_ALL", "TMPDIR", "USER")
    env = {name: os.environ[name] for name in keep if name in os.environ}
    env["PATH"] = "/usr/local/bin:/usr/bin:/bin"
    return env


def run(script: str, cwd: pathlib.Path, timeout: float = 600) -> str:
    """Run a bash script in a clean environment; its output, or a failure showing it."""
    done = subprocess.run(["bash", "-c", "set -e\n" + script], check=False, cwd=cwd,
                          env=clean_env(),
                          capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        pytest.fail(f"exit {done.returncode}:\n{script}\n{done.stdout[-4000:]}\n"
                    f"{done.stderr[-4000:]}")
    return done.stdout


@pytest.fixture(scope="module")
def workspace(tmp_path_factory: pytest.TempPathFactory) -> pathlib.Path:
    """The README's `catkin_make install`, as typed in the repository root (no
    Python given: the workspace's venv is the default), but with a workspace
    folder of its own, so that the build/ of `make build` stays as it is."""
    ws = tmp_path_factory.mktemp("catkin_ws")
    run(f"catkin_make --source {ROOT}/src -DCATKIN_ENABLE_TESTING=OFF "
        f"-j{os.cpu_count() or 2} install", cwd=ws)
    return ws


@pytest.mark.parametrize("fmu", FMUS)
def test_the_install_space_holds_each_fmu_and_fmpy_runs_it(workspace, fmu):
    import fmpy
    path = workspace / "install" / "share" / fmu
    assert path.is_file(), f"{path} was not installed"
    description = fmpy.read_model_description(str(path))
    assert description.coSimulation.modelIdentifier == path.stem
    result = fmpy.simulate_fmu(str(path), stop_time=0.01, step_size=0.001)
    assert result["time"][-1] == pytest.approx(0.01)


def test_the_install_space_holds_the_mil_container_and_its_input_files(workspace):
    import fmpy
    share = workspace / "install" / "share" / "as_mil"
    result = fmpy.simulate_fmu(str(share / "DevKitMiL.fmu"), stop_time=2.0, output_interval=0.001,
                               input=fmpy.util.read_csv(str(share / "profiles" / "S_TURN.csv")))
    assert result["v"][-1] > 0.25  # driving forward on the profile's first segment


def test_a_package_depending_on_fmi_adapter_builds_an_fmu_from_the_install_space(
        workspace, tmp_path):
    import fmpy
    # The consumer: the TransportDelay model as another package's own sources.
    package = tmp_path / "consumer_ws" / "src" / "fmu_consumer"
    shutil.copytree(ROOT / "src/fmi_adapter/test_fmus/transport_delay", package / "model")
    (package / "package.xml").write_text(
        '<?xml version="1.0"?>\n<package format="2">\n  <name>fmu_consumer</name>\n'
        '  <version>0.0.1</version>\n  <description>add_fmu() from an install space'
        '</description>\n  <maintainer email="test@example.com">test</maintainer>\n'
        '  <license>BSD</license>\n  <buildtool_depend>catkin</buildtool_depend>\n'
        '  <depend>fmi_adapter</depend>\n</package>\n')
    (package / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.10)\nproject(fmu_consumer C)\n"
        "find_package(catkin REQUIRED COMPONENTS fmi_adapter)\ncatkin_package()\n"
        "add_fmu(Consumer_fmu FMI_VERSION 2\n"
        '  MODEL_DIR "${CMAKE_CURRENT_SOURCE_DIR}/model"\n'
        '  MODEL_DESCRIPTION "${CMAKE_CURRENT_SOURCE_DIR}/model/fmi2ModelDescription.xml"\n'
        '  OUTPUT "${CATKIN_DEVEL_PREFIX}/share/fmu_consumer/TransportDelay.fmu")\n')
    # Debian's Python, which has no fmpy: the FMI headers must come from the install space.
    run(f"source {workspace}/install/setup.bash\n"
        f"catkin_make -C {tmp_path / 'consumer_ws'} -DPYTHON_EXECUTABLE=/usr/bin/python3",
        cwd=tmp_path)
    fmu = tmp_path / "consumer_ws/devel/share/fmu_consumer/TransportDelay.fmu"
    assert fmu.is_file()
    # Compiled from the installed SDK, not from this source tree.
    rules = (tmp_path / "consumer_ws/build/fmu_consumer/CMakeFiles/Consumer_fmu.dir"
             / "build.make").read_text()
    assert f"{workspace}/install/share/fmi_adapter/fmu_sdk/instance.c" in rules
    assert str(ROOT / "src") not in rules
    # y(t) = x(t - d): a step of x from 0 to 2 at t = 0.3 s, delayed by d = 0.5 s.
    signal = np.array([(0.0, 0.0), (0.3, 0.0), (0.3, 2.0), (1.0, 2.0)],
                      dtype=[("time", np.float64), ("x", np.float64)])
    result = fmpy.simulate_fmu(str(fmu), start_values={"d": 0.5}, input=signal,
                               stop_time=1.0, step_size=0.01, output=["y"])
    t, y = result["time"], result["y"]
    assert np.all(y[(t > 0.1) & (t < 0.75)] == 0.0)
    assert np.all(y[t > 0.85] == 2.0)


def test_a_node_script_imports_from_the_install_space_and_finds_the_installed_fmu(workspace):
    install = workspace / "install"
    script = install / "lib/path_filter/path_filter_node"
    assert script.read_text().startswith(f"#!{VENV_PYTHON}\n"), \
        "the installed node does not run the workspace's Python"
    out = run(f"source {install}/setup.bash\n"
              f"{VENV_PYTHON} -c 'import path_filter.node as n, as_sim.plant as p; "
              "print(n.__file__); print(n.default_fmu_path()); print(p._find_library())'",
              cwd=workspace)
    module, fmu, plant = out.split()
    assert module.startswith(f"{install}/lib/python3/dist-packages/path_filter/")
    assert fmu == f"{install}/share/path_filter/PathFilter.fmu"
    assert plant == f"{install}/lib/libas_plant.so"


def test_rosrun_runs_the_installed_path_filter_node(workspace, ros_master):
    import rospy
    from geometry_msgs.msg import TwistStamped

    from rosharness import Collector, Node, publish_until

    install = workspace / "install"
    rosrun = (f"source {install}/setup.bash && exec rosrun path_filter path_filter_node "
              "__name:=pf_installed velDes:=/inst/velDes velDesFil:=/inst/velDesFil")
    command = ["bash", "-c", rosrun]
    # As a new terminal: nothing of the test session's devel space.
    fresh = {name: "" for name in ("PYTHONPATH", "CMAKE_PREFIX_PATH", "ROS_PACKAGE_PATH",
                                   "LD_LIBRARY_PATH", "PKG_CONFIG_PATH")}
    with Node(ros_master, command, **fresh) as node, \
            Collector("/inst/velDesFil", TwistStamped) as out:
        pub = rospy.Publisher("/inst/velDes", TwistStamped, queue_size=10)

        def forward() -> TwistStamped:
            msg = TwistStamped()
            msg.header.stamp = rospy.Time.now()
            msg.twist.linear.x = 0.2
            return msg
        try:
            publish_until(pub, forward, lambda: out.messages, 30.0,
                          "an answer of the installed node")
        finally:
            pub.unregister()
        assert f"{install}/share/path_filter/PathFilter.fmu" in node.output()
