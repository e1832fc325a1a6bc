"""The offline MiL runner as a user calls it, bad input and Ctrl-C included."""
from __future__ import annotations

import csv
import json
import os
import pty
import select
import signal
import subprocess

import pytest

from as_mil.mil_cli import main
from as_mil.outputs import CSV_COLUMNS, written_atomically
from rosharness import drain, wait_for


def test_cli_writes_csv_json_and_plot(tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["--scenario", "S_TURN", "--mass", "150", "--filter", "reference",
               "--set", "h=0.001", "--csv", f"{out}.csv", "--json", f"{out}.json",
               "--plot", f"{out}.png"])
    assert rc == 0
    line = capsys.readouterr().out
    assert "S_TURN 150 kg filter=reference seed=1: turned" in line
    with open(f"{out}.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][:len(CSV_COLUMNS)] == CSV_COLUMNS
    assert len(rows) == 1 + 1300                     # one row per 10 ms over 13 s
    with open(f"{out}.json") as f:
        summary = json.load(f)
    assert summary["turned"] is True and summary["mass_kg"] == 150
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_cli_runs_the_feedback_filter_and_a_tuning_of_it(tmp_path, capsys):
    assert main(["--scenario", "S_FIELD", "--mass", "250", "--filter", "feedback",
                 "--json", str(tmp_path / "fb.json")]) == 0
    line = capsys.readouterr().out
    assert "S_FIELD 250 kg filter=feedback seed=1: turned" in line
    assert "0.00 s at the torque limit" in line
    summary = json.loads((tmp_path / "fb.json").read_text())
    assert summary["time_at_torque_limit_s"] == 0.0 and summary["peak_torque_Nm"] < 8.0
    assert main(["--scenario", "S_TURN", "--mass", "250", "--filter", "feedback",
                 "--filter-set", "torque_share=0.2", "--json", str(tmp_path / "t.json")]) == 0
    assert json.loads((tmp_path / "t.json").read_text())["filter_params"] == \
        {"torque_share": "0.2"}


def test_cli_names_a_bad_parameter(capsys):
    assert main(["--set", "mass_kg=3"]) == 2
    assert "unknown plant parameter 'mass_kg'" in capsys.readouterr().err


def test_a_plant_yaml_is_the_same_run_as_its_values_given_with_set(tmp_path):
    # calibrate's plant.yaml, as the launch and the study read it; --set goes on top
    plant = tmp_path / "plant.yaml"
    plant.write_text("mu_bore: 0.78  # fitted\nK_p: 18.75\n")

    def summary(*argv: str) -> dict:
        out = tmp_path / "s.json"
        assert main(["--scenario", "S_TURN", "--mass", "200", "--json", str(out), *argv]) == 0
        # the figures of the run, less how fast this machine made it
        return {k: v for k, v in json.loads(out.read_text()).items()
                if k not in ("plant_params", "real_time_factor")}
    from_yaml = summary("--plant-params", str(plant))
    assert from_yaml == summary("--set", "mu_bore=0.78", "--set", "K_p=18.75")
    assert from_yaml != summary()  # the file did move the plant
    assert summary("--plant-params", str(plant), "--set", "mu_bore=0.6") == \
        summary("--set", "K_p=18.75")  # the default mu_bore is 0.6


@pytest.mark.parametrize("text, words", [
    (None, "No such file"), ("mu_bor: 1\n", "unknown plant parameter 'mu_bor'"),
    ("m: 100\n", "the mass is --mass")])
def test_a_bad_plant_yaml_is_a_usage_error_naming_it(text, words, tmp_path, capsys):
    plant = tmp_path / "plant.yaml"
    if text is not None:
        plant.write_text(text)
    assert main(["--plant-params", str(plant)]) == 2
    err = capsys.readouterr().err
    assert "argument --plant-params" in err and words in err, err


def test_rosrun_mil_lists_the_parameters():
    out = subprocess.run(["rosrun", "as_mil", "mil", "--help"], capture_output=True, text=True,
                         check=True).stdout
    assert "k_stic" in out and "sigma_rel" in out and "--filter" in out


def test_the_console_script_is_on_path():
    out = subprocess.run(["devkit_mil", "--scenario", "S_BF", "--mass", "200", "--filter",
                          "reference"], capture_output=True, text=True, check=True).stdout
    assert out.startswith("S_BF 200 kg filter=reference seed=1: no turn commanded")


# ------------------------------------------------------------ bad input: one line, the option named

USAGE = 2


@pytest.mark.parametrize("argv, words", [
    (["--seed", "-1"], "argument --seed: -1 is invalid: it must be an integer >= 0"),
    (["--seed", "abc"], "argument --seed: 'abc' is not an integer >= 0"),
    (["--mass", "0"], r"argument --mass: 0 is invalid: it must be a number in (0, 2000] kg"),
    (["--mass", "nan"], "argument --mass: nan is invalid: it must be a number in (0, 2000] kg"),
    (["--mass", "abc"], "argument --mass: 'abc' is not a number in (0, 2000] kg"),
    (["--mass", "1e400"], "argument --mass: 1e400 is invalid: it must be a number in (0, 2000]"),
    (["--direction", "0"], "argument --direction: 0 is invalid: it must be -1 (CW) or 1 (CCW)"),
    (["--direction", "1.0"], "argument --direction: '1.0' is not -1 (CW) or 1 (CCW)"),
    (["--duration", "1e308"], ("--duration 1e+308 s at the step h = 0.001 s is more than 1e308 "
                               "steps: a run records every step")),
    (["--duration", "-1"], "argument --duration: -1 is invalid: it must be a number of seconds"),
    (["--duration", "1e9"], "--duration 1e+09 s at the step h = 0.001 s is 1000000000000 steps"),
    (["--set", "x_G=1.5"], ("argument --set: plant parameters x_G = 1.5, y_G = 0 m: the centre "
                           "of gravity must lie inside the support polygon")),
    (["--set", "nosuch=1"], "argument --set: unknown plant parameter 'nosuch'"),
    (["--set", "m=abc"], "argument --set: m=abc: the mass is --mass, not a --set item"),
    (["--mass", "150", "--set", "m=250"], "argument --set: m=250: the mass is --mass"),
    (["--set", "h"], "argument --set: 'h': expected NAME=VALUE"),
    (["--csv", "/no/such/dir/run.csv"], "argument --csv: the folder /no/such/dir does not exist"),
    (["--plot", "/no/such/dir/run.png"], "argument --plot: the folder /no/such/dir does not"),
    (["--json", "/no/such/dir/run.json"], "argument --json: the folder /no/such/dir does not"),
    (["--plot", "{tmp}/run.xyz"], "argument --plot: {tmp}/run.xyz: the extension 'xyz' is not"),
    (["--json", "{tmp}"], "argument --json: {tmp} is a directory"),
    (["--scenario", "S_NONE"], "argument --scenario: invalid choice: 'S_NONE'"),
    (["--filter", "fmi"], "argument --filter: invalid choice: 'fmi'"),
    (["--filter", "feedback", "--filter-set", "torque_shar=0.3"],
     "argument --filter-set: filter feedback: unknown Path Filter parameter 'torque_shar'; did "
     "you mean torque_share?"),
    (["--filter", "feedback", "--filter-set", "w_max=fast"],
     "argument --filter-set: filter feedback: parameter w_max = 'fast' is not a number"),
    (["--filter", "feedback", "--filter-set", "lead_angle=2"],
     "parameter lead_angle = 2 is invalid: it must be in (0, 1.5708) rad"),
    (["--filter", "feedback", "--filter-set", "T_yaw"], "argument --filter-set: 'T_yaw': expected "
                                                        "NAME=VALUE"),
    (["--filter-set", "w_max=5"], "argument --filter-set: --filter off has no parameters"),
    (["--filter", "fmu", "--filter-set", "estimator=measured"],
     "estimator 1 needs trail_c > 0 m"),
    (["--filter", "feedback", "--filter-set", "estimator=kalman"],
     "estimator = 'kalman' is invalid: it must be one of 'paper', 'measured'"),
    (["--scenario", "S_REV", "--direction", "1"], "argument --direction: scenario S_REV has no "
                                                   "parameter 'direction'"),
    # before: the text of Python's TypeError, "s_field() got an unexpected keyword argument"
    (["--scenario", "S_FIELD", "--direction", "-1"],
     "argument --direction: scenario S_FIELD has no parameter 'direction' (its parameters: v, w, "
     "hold, gap, ramp; S_TURN has it)"),
    # before: the JSON written over the CSV without a word
    (["--csv", "{tmp}/run.out", "--json", "{tmp}/run.out"],
     "argument --json: {tmp}/run.out is the file of --csv too; give each output a file of its own"),
    (["--csv", "{tmp}/run.png", "--plot", "{tmp}/./run.png"],
     "argument --plot: {tmp}/./run.png is the file of --csv too"),
    (["--plot", "{tmp}/run.png", "--json", "{tmp}/../{name}/run.png"],
     "argument --json: {tmp}/../{name}/run.png is the file of --plot too"),
    (["--fmu", "/no/such.fmu"], "argument --fmu: --filter off runs no FMU"),
    (["--filter", "reference", "--fmu", "x.fmu"], "--filter reference runs no FMU"),
])
def test_a_usage_error_is_one_line_naming_the_option(argv, words, tmp_path, capsys):
    def placed(text: str) -> str:
        return text.replace("{tmp}", str(tmp_path)).replace("{name}", tmp_path.name)
    argv = [placed(a) for a in argv]
    assert main(argv) == USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("mil: error: ")
    assert placed(words) in err
    assert list(tmp_path.iterdir()) == []


def test_a_run_cut_before_its_turn_did_not_turn(tmp_path, capsys):
    # before: "turned" (90 % of the no yaw commanded in 0.5 s is reached by any yaw)
    assert main(["--duration", "0.5", "--json", str(tmp_path / "s.json")]) == 0
    assert ": no turn commanded, yaw +0.000 of +0.000 rad" in capsys.readouterr().out
    with open(tmp_path / "s.json") as f:
        assert json.load(f)["turned"] is None


def test_a_missing_fmu_is_a_run_error(capsys, tmp_path):
    assert main(["--filter", "fmu", "--fmu", str(tmp_path / "none.fmu")]) == 1
    err = capsys.readouterr().err
    assert err == f"mil: --filter fmu: the Path Filter FMU cannot be used: FMU file not found: " \
                  f"{tmp_path / 'none.fmu'}\n"


def test_without_a_built_fmu_rosrun_mil_says_so(tmp_path):
    # a workspace without the build: nothing on CMAKE_PREFIX_PATH has PathFilter.fmu
    env = dict(os.environ, CMAKE_PREFIX_PATH=str(tmp_path))
    done = subprocess.run(["devkit_mil", "--filter", "fmu", "--duration", "0.1"], env=env,
                          capture_output=True, text=True, check=False)
    assert done.returncode == 1
    assert done.stderr.startswith("mil: --filter fmu: the Path Filter FMU cannot be used: "
                                  "PathFilter.fmu is not in any workspace")
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1


def test_an_unwritable_output_is_a_run_error(tmp_path, capsys, monkeypatch):
    from as_mil import mil_cli

    def refuse(run, path):
        raise PermissionError(13, "Permission denied", path)
    monkeypatch.setattr(mil_cli, "write_csv", refuse)
    assert main(["--duration", "0.1", "--csv", str(tmp_path / "run.csv")]) == 1
    assert capsys.readouterr().err == f"mil: cannot write {tmp_path / 'run.csv'}: " \
                                      "Permission denied\n"


def test_outputs_write_through_a_link_and_never_replace_a_device(tmp_path, capsys):
    target = tmp_path / "real.json"
    link = tmp_path / "link.json"
    link.symlink_to(target)
    assert main(["--duration", "0.1", "--json", str(link)]) == 0
    assert link.is_symlink() and json.loads(target.read_text())["scenario"] == "S_TURN"
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    assert main(["--duration", "0.1", "--csv", str(fifo)]) == 2
    assert f"{fifo} is not a regular file" in capsys.readouterr().err
    assert fifo.exists() and not fifo.is_file()          # still the pipe
    with pytest.raises(OSError, match="not a regular file"):
        with written_atomically(str(fifo)):
            pass
    assert not fifo.is_file()


# ------------------------------------------------------------ interrupted runs and writes

def test_ctrl_c_mid_run_is_one_line_exit_130_and_no_output(tmp_path):
    master, slave = pty.openpty()          # a terminal, so the progress bar shows the run began
    argv = ["devkit_mil", "--duration", "200", "--set", "pgs_tolerance=0", "--set",
            "pgs_sweeps=1000", "--csv", str(tmp_path / "run.csv"), "--json",
            str(tmp_path / "run.json"), "--plot", str(tmp_path / "run.png")]
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, start_new_session=True)
    os.close(slave)
    seen = b""
    try:
        def progress():
            nonlocal seen
            if select.select([master], [], [], 0.1)[0]:
                seen += os.read(master, 4096)
            return b"[" in seen
        wait_for(progress, 60.0, interval=0.0, what="the progress bar")
        proc.send_signal(signal.SIGINT)
        assert proc.wait(30) == 130
        seen += drain(master)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    text = seen.decode(errors="replace")
    assert "Traceback" not in text and "100.0%" not in text
    assert text.rstrip().splitlines()[-1] == "mil: interrupted; no output written"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fault", [RuntimeError, KeyboardInterrupt])
def test_an_interrupted_write_leaves_no_file(tmp_path, fault):
    target = tmp_path / "summary.json"
    with pytest.raises(fault), written_atomically(str(target)) as tmp:
        with open(tmp, "w") as f:
            f.write('{"half": ')
        raise fault()
    assert list(tmp_path.iterdir()) == []
    with written_atomically(str(target)) as tmp, open(tmp, "w") as f:
        f.write("{}")
    assert [p.name for p in tmp_path.iterdir()] == ["summary.json"]
    assert target.read_text() == "{}"
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask    # as open() makes it, not 0600
