"""The DevKit launch's argument check (launch/devkit_check.py) and the exit
status of scripts/run_launch.py, without ROS."""
from __future__ import annotations

import ast
import importlib.util
import re
import subprocess
import sys
import types

import pytest

from conftest import ROOT


def load(relative: str) -> types.ModuleType:
    spec = importlib.util.spec_from_file_location(relative.replace("/", "_")[:-3],
                                                  ROOT / relative)
    assert spec is not None and spec.loader is not None, relative
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module   # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


check = load("launch/devkit_check.py")
run_launch = load("scripts/run_launch.py")

VALID = ["--path_filter=true", "--record=true", "--mass=250", "--input=profile",
         "--profile=S_TURN", "--sim_speed=fast"]


def test_valid_arguments_give_the_summary_and_create_the_bag_dir(tmp_path, capsys):
    bag_dir = tmp_path / "a" / "b"
    assert check.main(VALID + [f"--bag_dir={bag_dir}"]) == 0
    assert bag_dir.is_dir()
    assert capsys.readouterr().out.strip() == (
        f"S_TURN at 250 kg, Path Filter on, sim_speed fast, bags in {bag_dir}")
    assert check.main(VALID + ["--plant=fmu", f"--bag_dir={bag_dir}"]) == 0
    assert "filter and plant as FMUs" in capsys.readouterr().out


def test_the_feedback_filter_is_a_choice_of_path_filter(tmp_path, capsys):
    args = [a for a in VALID if not a.startswith("--path_filter")]
    assert check.main(args + ["--path_filter=Feedback", f"--bag_dir={tmp_path}"]) == 0
    assert "Path Filter feedback" in capsys.readouterr().out


def test_without_recording_the_bag_dir_is_left_alone(tmp_path):
    args = [a for a in VALID if not a.startswith("--record")]
    assert check.main(args + ["--record=false", f"--bag_dir={tmp_path / 'x'}"]) == 0
    assert not (tmp_path / "x").exists()


@pytest.mark.parametrize("arg,words", [
    ("--mass=abc", ["mass:=abc", "a number"]),
    ("--mass=0", ["mass:=0", "(0, 2000] kg"]),
    ("--sim_speed=Fast", ["sim_speed:=Fast", "fast, realtime"]),
    ("--input=mouse", ["input:=mouse", "profile, joystick, keyboard"]),
    ("--profile=S_X", ["profile:=S_X", "S_FIELD"]),
    ("--path_filter=1", ["path_filter:=1", "true, false, feedback"]),
    ("--plant=FMU", ["plant:=FMU", "sim, fmu"]),
    ("--compliance=yes", ["compliance:=yes", "plant parameter compliance = 'yes'"]),
    ("--load_transfer=2", ["load_transfer:=2", "an integer in [0, 1]"]),
    # roslaunch's "could not convert string to float", or the node's FATAL
    # about system/components/plant/step_size after the master had started
    ("--plant_step=abc", ["plant_step:=abc", "a number of seconds > 0"]),
    ("--plant_step=0", ["plant_step:=0", "a number of seconds > 0"]),
    ("--plant_step=-0.01", ["plant_step:=-0.01", "a number of seconds > 0"]),
    ("--plant_step=nan", ["plant_step:=nan", "a number of seconds > 0"]),
])
def test_a_bad_argument_is_one_line_naming_it(arg, words, tmp_path, capsys):
    name = arg.split("=")[0]
    args = [a for a in VALID if not a.startswith(name + "=")] + [arg]
    assert check.main(args + [f"--bag_dir={tmp_path}"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("[FATAL] devkit.launch: ")
    for word in words:
        assert word in err[0]


def test_a_plant_step_is_for_the_fmu_plant_only(tmp_path, capsys):
    # with plant:=sim it was dropped without a word
    assert check.main(VALID + ["--plant_step=0.01", f"--bag_dir={tmp_path}"]) == 1
    assert "plant_step:=0.01 is invalid: it is the plant FMU's step, for plant:=fmu" in \
        capsys.readouterr().err
    assert check.main(VALID + ["--plant=fmu", "--plant_step=0.01", f"--bag_dir={tmp_path}"]) == 0


@pytest.mark.parametrize("text,words", [
    ("[1, 2]\n", "a mapping of plant parameter names to numbers (sigma_rel: 0.0), not list"),
    ("tau_I: [1]\n", "'tau_I' is a list"),
    ("a: [b\n", "not valid YAML"),
    (None, "cannot be read (No such file or directory)"),
])
def test_plant_params_that_reach_no_plant_are_refused(text, words, tmp_path, capsys):
    # a list was loaded into the FMU plant's parameters, replaced by the
    # launch's own m, and the run went on with the defaults without a word
    path = tmp_path / "plant.yaml"
    if text is not None:
        path.write_text(text)
    assert check.main(VALID + [f"--plant_params={path}", f"--bag_dir={tmp_path}"]) == 1
    err = capsys.readouterr().err
    assert f"plant_params:={path} is invalid: " in err and words in err
    path.write_text("tau_I: 0.01\nsigma_rel: 0\n")
    assert check.main(VALID + [f"--plant_params={path}", f"--bag_dir={tmp_path}"]) == 0


def test_a_bag_dir_that_is_a_file_is_refused(tmp_path):
    afile = tmp_path / "f"
    afile.write_text("")
    with pytest.raises(check.LaunchArgError, match="exists and is not a folder"):
        check.prepare_bag_dir(str(afile))
    with pytest.raises(check.LaunchArgError, match="cannot be created"):
        check.prepare_bag_dir(str(afile / "sub"))


@pytest.mark.parametrize("path, words", [
    # rosbag record runs in ROS_HOME and expands no ~: before, the check made
    # the folder it was given and rosbag wrote (or failed to write) elsewhere
    ("relative/bags", "bag_dir:=relative/bags is invalid: it must be an absolute path"),
    ("~/bags", "bag_dir:=~/bags is invalid: it must be an absolute path (rosbag record runs in "
               "ROS_HOME, ~/.ros, and expands no ~"),
    ("{tmp}/it's", "it must not hold a ' (the launch quotes the path with it for rosbag record)"),
    ("", "bag_dir:= is invalid: it must name a folder"),
    (" ", "it must name a folder"),
])
def test_a_bag_dir_rosbag_would_take_otherwise_is_refused(tmp_path, path, words):
    with pytest.raises(check.LaunchArgError, match=re.escape(words.replace("{tmp}",
                                                                           str(tmp_path)))):
        check.prepare_bag_dir(path.replace("{tmp}", str(tmp_path)))


def test_a_bag_dir_with_a_space_is_one_argument_of_rosbag_record(tmp_path):
    # before: -o /a/my bags/devkit_... split in two, and rosbag record aborted (exit -6)
    folder = tmp_path / "my bags"
    assert check.prepare_bag_dir(str(folder)) == str(folder) and folder.is_dir()
    probe = ("from roslaunch.node_args import get_node_args; "
             f"print(repr(get_node_args('/record', [{str(ROOT / 'launch/devkit.launch')!r}])))")
    out = subprocess.run([sys.executable, "-c", probe, f"bag_dir:={folder}", "mass:=150"],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    argv = ast.literal_eval(out.strip().splitlines()[-1])
    assert argv[argv.index("-o") + 1] == f"{folder}/devkit_150kg_filter-on"


def test_empty_launch_arguments_are_named(tmp_path):
    assert check.empty_launch_args(["roslaunch", "a.launch", "bag_dir:=", "mass:= ",
                                    "record:=true", "x:=y"]) == ["bag_dir", "mass"]
    # roslaunch drops `name:=` without a word (before: the bags went into the
    # repository's bags/runs); the check reads roslaunch's own command line
    done = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                           "bag_dir:="], capture_output=True, text=True, timeout=60)
    # (--dump-params ends with status 0 whatever it met: the words say it)
    assert "Unable to load file" in done.stderr
    assert ("[FATAL] devkit.launch: bag_dir:= is invalid: an empty value is dropped by "
            "roslaunch, which would run with the argument's default instead") in done.stderr
    assert check.launching_command_line() == []  # called by hand (pytest): no launch to read


# ------------------------------------------------------------- run_launch
def watch(*endings, done_by="manual_input"):
    w = run_launch.RunWatch(done_by=done_by)
    for name, code, required in endings:
        w.ended(name, code, required, grace=3.0)
    return w


def test_the_profile_player_ending_well_is_success():
    assert run_launch.exit_status(watch(("manual_input-2", 0, True)), None) == 0


@pytest.mark.parametrize("ending", [
    ("engine_sim-4", 1, True),       # refused its parameters
    ("engine_sim-4", 0, True),       # ended (SIGINT) before the profile's end
    ("record-5", 0, True),           # recorder stopped: the bag is cut
    ("PathFilter-3", -9, False),     # killed
    ("manual_input-2", -9, True),
])
def test_any_other_end_is_failure(ending):
    w = watch(ending)
    assert run_launch.exit_status(w, None) == 1
    assert [e.name for e in w.failures()] == [ending[0]]


def test_a_node_that_is_not_required_stops_the_launch_after_the_grace():
    w = watch(("PathFilter-3", -9, False))
    assert w.stop_at == pytest.approx(w.endings[0].after + w.started + 3.0, abs=0.1)
    assert watch(("engine_sim-4", 1, True)).stop_at is None   # roslaunch stops it at once


def test_a_respawned_node_neither_stops_the_launch_nor_fails_it_when_it_ends_well():
    # roslaunch starts it again: its end was taken for a node lost, and the
    # launch stopped after the grace
    w = run_launch.RunWatch(done_by="manual_input")
    w.ended("heartbeat-6", 0, False, grace=3.0, respawn=True)
    w.ended("heartbeat-6", 0, False, grace=3.0, respawn=True)
    assert w.stop_at is None and run_launch.exit_status(w, None) == 0
    w.ended("heartbeat-6", 1, False, grace=3.0, respawn=True)   # a crash: respawned too
    assert w.stop_at is None and run_launch.exit_status(w, None) == 1
    assert [e.describe() for e in w.failures()] == [
        f"node heartbeat-6 exited with status 1 after {w.endings[-1].after:.1f} s"]


def test_without_done_by_any_required_node_ending_well_is_success():
    assert run_launch.exit_status(watch(("record-5", 0, True), done_by=None), None) == 0
    assert run_launch.exit_status(watch(("PathFilter-3", 0, False), done_by=None), None) == 1


def test_a_signal_gives_128_plus_its_number():
    assert run_launch.exit_status(watch(), 2) == 130
    assert run_launch.exit_status(watch(), 15) == 143


def test_an_ending_says_how():
    assert run_launch.Ending("PathFilter-3", -9, False, 4.2).describe() == \
        "node PathFilter-3 was killed by signal 9 after 4.2 s"
    assert run_launch.Ending("engine_sim-4", 1, True, 1.0).describe() == \
        "required node engine_sim-4 exited with status 1 after 1.0 s"


def test_the_master_uri_takes_the_port(monkeypatch):
    monkeypatch.setenv("ROS_MASTER_URI", "http://127.0.0.1:11311")
    assert run_launch.master_uri(40000) == "http://127.0.0.1:40000"
    assert run_launch.master_uri(None) == "http://127.0.0.1:11311"


def test_the_model_switches_are_in_the_summary(tmp_path, capsys):
    assert check.main(VALID + ["--compliance=1", "--load_transfer=1",
                               f"--bag_dir={tmp_path}"]) == 0
    assert capsys.readouterr().out.startswith(
        "S_TURN at 250 kg, compliance, load transfer, Path Filter on")


def test_the_launch_passes_the_model_switches_to_the_engine_simulator(tmp_path):
    import subprocess
    out = subprocess.run(["roslaunch", "--dump-params", str(ROOT / "launch/devkit.launch"),
                          "compliance:=1", "load_transfer:=1", f"bag_dir:={tmp_path}"],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    assert "/engine_sim/compliance: 1" in out and "/engine_sim/load_transfer: 1" in out


@pytest.mark.parametrize("name", ["S_FIELD", "s_field", "S_Turn", "s-field", "nope", ""])
def test_the_launch_check_and_the_profile_player_agree_on_a_profile(name, tmp_path):
    # devkit_check passes a profile manual_input_node then plays, and refuses
    # one it would refuse: the same rule, not two
    from as_core.profiles import ProfileError
    from as_sim.manual_input_node import PARAMS, profile_to_play
    from node_kit.params import ParameterError, check_params
    launch_ok = check.main([a for a in VALID if not a.startswith("--profile")]
                           + [f"--profile={name}", f"--bag_dir={tmp_path}"]) == 0
    try:
        cfg = check_params(PARAMS, {"profile": name})
        profile_to_play(cfg)
        node_ok = True
    except (ParameterError, ProfileError):
        node_ok = False
    assert launch_ok == node_ok


@pytest.mark.parametrize("option", [["-p", "99999"], ["-p", "-5"], ["-p", "0"], ["-p", "x"],
                                    ["--grace", "nan"], ["--grace", "-1"],
                                    ["--grace", "inf"], ["--grace", "soon"],
                                    ["--done-by", "no such node"]])
def test_a_bad_option_is_a_usage_error(option, capsys):
    with pytest.raises(SystemExit) as done:
        run_launch.parse([*option, str(ROOT / "launch/devkit.launch")])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert option[0] in err and option[1] in err, err


@pytest.mark.parametrize("uri", ["foo", "http://[::1", "http://127.0.0.1:abc"])
def test_a_master_uri_rosgraph_cannot_use_is_a_usage_error(uri, capsys, monkeypatch):
    # rosgraph died on it in a ValueError traceback
    monkeypatch.setenv("ROS_MASTER_URI", uri)
    with pytest.raises(SystemExit) as done:
        run_launch.parse(["-p", "11311", str(ROOT / "launch/devkit.launch")])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"run_launch.py: error: ROS_MASTER_URI {uri!r} is no master's "
                          "address"), err


def test_a_mistyped_launch_argument_is_refused_with_the_close_name(capsys):
    with pytest.raises(SystemExit) as done:
        run_launch.parse([str(ROOT / "launch/devkit.launch"), "mas:=250", "seed:=3"])
    assert done.value.code == 2
    err = capsys.readouterr().err
    assert "mas is not an argument" in err and "did you mean mass" in err, err
    assert "seed" not in err.split("error:")[1], err


def test_an_argument_the_launch_file_fixes_cannot_be_given(capsys):
    with pytest.raises(SystemExit):
        run_launch.parse([str(ROOT / "launch/devkit.launch"), "filter_tag:=off"])
    assert "filter_tag is set by the launch file itself" in capsys.readouterr().err


def test_every_argument_the_launch_declares_may_be_given():
    settable, fixed = run_launch.launch_file_args(str(ROOT / "launch/devkit.launch"))
    assert {"mass", "path_filter", "record", "bag_dir", "seed"} <= settable
    assert {"fast", "filter_tag", "filter_on", "fmu", "plant_tag", "recording", "bag_prefix",
            "recorded"} == fixed
    args = run_launch.parse([str(ROOT / "launch/devkit.launch"),
                             *(f"{name}:=x" for name in sorted(settable))])
    assert len(args.args) == len(settable)


def test_the_nodes_of_the_launch_are_known_by_their_global_names(tmp_path):
    assert sorted(run_launch.launch_node_names(str(ROOT / "launch/devkit.launch"))) == \
        ["/PathFilter", "/devkit_fmus", "/engine_sim", "/manual_input", "/record"]
    nested = tmp_path / "nested.launch"
    nested.write_text('<launch><group ns="a"><node name="n" pkg="p" type="t" ns="b"/>'
                      '</group><node name="top" pkg="p" type="t"/></launch>')
    assert run_launch.launch_node_names(str(nested)) == ["/a/b/n", "/top"]


def test_keyboard_input_without_xterm_is_refused_naming_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))        # no xterm on it
    argv = [a if not a.startswith("--input") else "--input=keyboard" for a in VALID]
    assert check.main(argv + [f"--bag_dir={tmp_path}"]) == 1
    err = capsys.readouterr().err
    assert "input:=keyboard" in err and "xterm is not installed" in err, err


def test_a_reader_gone_before_the_summary_is_a_quiet_interrupted_end(tmp_path):
    # roslaunch interrupted while it loads the file stops reading the check's
    # output: the check ends as interrupted, without a traceback
    import subprocess
    done = subprocess.Popen([sys.executable, str(ROOT / "launch/devkit_check.py"), *VALID,
                             f"--bag_dir={tmp_path / 'bags'}"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert done.stdout is not None and done.stderr is not None
    done.stdout.close()
    err = done.stderr.read().decode()
    assert done.wait(60) == 130 and "Traceback" not in err and "Error" not in err, err


def test_run_launch_ties_the_nodes_it_starts_to_itself():
    # the parent-death signal set in the child, before it runs the node
    import subprocess
    tied = run_launch.NodesDieWithUs()
    child = tied.Popen([sys.executable, "-c", "import ctypes, signal; sig = ctypes.c_int(); "
                        "ctypes.CDLL(None).prctl(2, ctypes.byref(sig), 0, 0, 0); "
                        "print(sig.value)"], stdout=subprocess.PIPE, text=True)
    out, _ = child.communicate(timeout=60)
    assert int(out) == int(run_launch.signal.SIGINT)
    assert tied.PIPE == subprocess.PIPE   # the rest of the module as it is


@pytest.mark.parametrize("option, words", [
    (["-p", "x"], "argument -p/--port: 'x' is not a port number (1 to 65535)"),
    (["-p", "99999"], "argument -p/--port: 99999 is invalid: it must be a port number (1 to 65535)"),
    (["--grace", "-1"], "argument --grace: -1 is invalid: it must be a finite number of seconds >= 0"),
])
def test_run_launch_words_a_bad_number_as_the_other_tools_do(option, words, capsys):
    with pytest.raises(SystemExit):
        run_launch.parse([*option, str(ROOT / "launch/devkit.launch")])
    assert words in capsys.readouterr().err


def test_a_launch_whose_master_another_launch_started_at_once_says_so():
    # two run_launch on one port at the same instant: both start a master,
    # the other's wins, and roslaunch's words were only about run_ids
    error = RuntimeError(
        "run_id on parameter server does not match declared run_id: "
        "b11a1cea-f9e5-11f1-a50c-02fc00000001 vs b11e2c7c-f9e5-11f1-8c34-02fc00000001")
    assert run_launch.not_started(error, "http://127.0.0.1:43683") == (
        "another launch started a master on http://127.0.0.1:43683 at the same time (its run_id "
        "is on the parameter server); wait for it to end, or give this one a master of its own "
        "(-p PORT)")


def test_a_command_that_failed_while_the_file_loaded_is_named_without_its_tag():
    error = RuntimeError("Invalid <param> tag: Cannot load command parameter [run]: command "
                         "[['setsid', 'x',\n 'y']] returned with code [1]. \n\nParam xml is "
                         "<param command=\"...\"/>")
    assert run_launch.not_started(error, "http://127.0.0.1:1") == (
        "Invalid <param> tag: Cannot load command parameter [run]: the command returned with "
        "code [1].")
