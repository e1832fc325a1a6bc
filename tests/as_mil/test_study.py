"""The tuning study (as_mil.study, `devkit_study`) as a user runs it: its
table against the cases it ran, resuming, Ctrl-C and kill -9, dead workers
local and on a real Dask cluster, bad input, and best.yaml through
path_filter_node."""
from __future__ import annotations

import concurrent.futures as cf
import csv
import json
import os
import pty
import re
import select
import signal
import subprocess
import sys

import pytest
import yaml

from as_mil.case import TARGETS, Case, run_case, target_measures
from as_mil.errors import StudyError
from as_mil.study import executors
from as_mil.study.results import yaml_float
from as_mil.study.spec import SEARCH, StudySpec, grid_values
from as_mil.study_cli import main
from conftest import ROOT
from daskharness import DaskCluster
from rosharness import Node, drain, free_port, wait_for

GRID = ["--grid", "torque_share=0.3,0.4"]
SMALL = ["--mass", "150,250", "--seed", "1", *GRID]   # 2 unfiltered + 4 runs
KILLED = ["--mass", "150,200,250", "--seed", "1,2", "--grid",      # 6 + 30 runs, to kill in
          "torque_share=0.3,0.35,0.4,0.45,0.5"]


def rows(out) -> list[dict[str, str]]:
    with open(os.path.join(out, "study.csv"), newline="") as f:
        return list(csv.DictReader(f))


def study_cmd(out, *args) -> list[str]:
    return [sys.executable, "-m", "as_mil.study_cli", "--out", str(out), *args]


# ------------------------------------------------------------ the table and what it says

@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("small")
    assert main(["--out", str(out), *SMALL]) == 0
    return out


def test_a_row_per_run_holds_the_parameters_and_the_figures_of_that_case(small):
    table = rows(small)
    assert sorted((r["filter"], r["mass_kg"], r["torque_share"]) for r in table) == [
        ("feedback", "150.0", "0.3"), ("feedback", "150.0", "0.4"),
        ("feedback", "250.0", "0.3"), ("feedback", "250.0", "0.4"),
        ("off", "150.0", ""), ("off", "250.0", "")]
    assert all(r["status"] == "ok" and r["seed"] == "1" for r in table)
    # the filter's other settings in force are columns too (config/feedback.yaml)
    assert {r["w_max"] for r in table if r["filter"] == "feedback"} == {"1.0"}
    # one row, recomputed here through as_mil.case alone
    row = next(r for r in table if r["mass_kg"] == "250.0" and r["torque_share"] == "0.3")
    case = run_case(Case("S_FIELD", 250.0, 1, "feedback", {"torque_share": 0.3}))
    base = run_case(Case("S_FIELD", 250.0, 1, "off"))
    figs = target_measures(case, base)
    for key in TARGETS:
        assert float(row[key]) == pytest.approx(figs[key], rel=1e-12)
    assert float(row["effort"]) == pytest.approx(figs["worst_peak_ratio"], rel=1e-12)
    assert float(row["transfer_time_s"]) == pytest.approx(case["transfer_time_s"], rel=1e-12)
    assert float(row["turn_cw_after_forward_peak_current_A"]) == \
        pytest.approx(case["turn_cw_after_forward_peak_current_A"], rel=1e-12)
    assert json.loads(row["measures_json"])["segments"] == json.loads(json.dumps(
        case["segments"]))


def test_the_best_set_misses_no_target_and_is_the_quickest_of_those(small):
    table = [r for r in rows(small) if r["filter"] == "feedback"]
    by_share: dict[str, list[dict]] = {}
    for r in table:
        by_share.setdefault(r["torque_share"], []).append(r)
    clean = {share: max(float(r["transfer_time_s"] or "inf") for r in runs)
             for share, runs in by_share.items() if all(r["misses"] == "0" for r in runs)}
    assert clean, "no set meets every target: the choice is not tested"
    best = yaml.safe_load((small / "best.yaml").read_text())
    assert best["torque_share"] == float(min(clean, key=clean.get))
    assert best["estimator"] == "measured" and best["trail_c"] == 0.04
    text = (small / "targets.md").read_text()
    assert "| off | 250 |" in text and "| feedback (best" in text
    assert (small / "pareto.png").stat().st_size > 20_000


def test_a_second_call_runs_nothing_again_and_a_longer_grid_only_what_is_new(small, capsys):
    before = rows(small)
    assert main(["--out", str(small), *SMALL]) == 0
    assert "all 6 runs are in" in capsys.readouterr().out
    assert rows(small) == before
    assert main(["--out", str(small), "--mass", "150,250", "--seed", "1",
                 "--grid", "torque_share=0.3,0.4,0.5"]) == 0
    assert "8 runs (6 in study.csv already)" in capsys.readouterr().out
    after = rows(small)
    assert len(after) == 8 and [r for r in after if r["torque_share"] != "0.5"] == before


def test_another_studys_folder_is_refused(small, capsys):
    assert main(["--out", str(small), "--filter", "paper", "--mass", "150", "--seed", "1"]) == 1
    err = capsys.readouterr().err
    assert "holds a study of the parameters w_max, trail_c, torque_share" in err
    assert "this one has w_max, T_phi, T_w, trail_c: give another --out" in err


def test_a_table_that_is_no_study_is_refused(tmp_path, capsys):
    (tmp_path / "study.csv").write_text("a,b\n1,2\n")
    assert main(["--out", str(tmp_path), "--mass", "150", "--seed", "1"]) == 1
    assert "is no study table (it lacks the columns status, filter" in capsys.readouterr().err


# ------------------------------------------------------------ interrupted, killed, resumed

def test_a_broken_middle_line_is_named_and_its_run_done_again(tmp_path, capsys):
    # a hand edit, a disk that lost a block: before, a traceback (a TypeError
    # in float() or json.loads) on resume
    assert main(["--out", str(tmp_path), *SMALL]) == 0
    lines = (tmp_path / "study.csv").read_text().splitlines()
    assert len(lines) == 7
    broken = [lines[0], lines[1], lines[2][:40], lines[3] + lines[4],
              lines[5].replace(",1,", ",x1,", 1), lines[6]]
    (tmp_path / "study.csv").write_text("\n".join(broken) + "\n")
    capsys.readouterr()
    assert main(["--out", str(tmp_path), *SMALL]) == 0
    out = capsys.readouterr()
    columns = len(lines[0].split(","))
    path = tmp_path / "study.csv"
    for said in (f"study: {path}: line 3: ", f"study: {path}: line 4: {2 * columns - 1} fields "
                 f"for the {columns} columns: the row is left out and its run done again",
                 f"study: {path}: line 5: its key columns do not read (invalid literal for "
                 "int() with base 10: 'x1'): the row is left out and its run done again"):
        assert said in out.out, out.out
    assert "6 runs (2 in study.csv already)" in out.out and "Traceback" not in out.err
    table = rows(tmp_path)
    assert len(table) == 6 and all(r["status"] == "ok" for r in table)


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_kill_9_mid_study_leaves_a_readable_table_and_the_same_command_resumes(tmp_path):
    argv = study_cmd(tmp_path, *KILLED)
    proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        def some():
            try:
                return len(rows(tmp_path)) >= 12
            except FileNotFoundError:
                return False
        wait_for(some, 120.0, 0.05, "rows in study.csv")
        os.killpg(proc.pid, signal.SIGKILL)   # the study and its workers, as an OOM kill would
        proc.wait(10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    with open(tmp_path / "study.csv", newline="") as f:
        table = list(csv.reader(f))
    assert all(len(r) == len(table[0]) for r in table)     # whole rows only
    done = len(table) - 1
    assert 12 <= done < 36
    # a row cut short by a kill in the middle of its write: dropped when resumed
    with open(tmp_path / "study.csv", "a") as f:
        f.write("ok,feedback,S_FIELD,150.0,1,1.0,0.04")
    again = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert "dropped a last row cut short" in again.stdout
    assert f"36 runs ({done} in study.csv already)" in again.stdout
    keys = [(r["filter"], r["mass_kg"], r["seed"], r["torque_share"]) for r in rows(tmp_path)]
    assert len(keys) == len(set(keys)) == 36


def test_ctrl_c_keeps_the_finished_runs_and_says_how_to_resume(tmp_path):
    master, slave = pty.openpty()          # a terminal: the progress bar shows
    argv = study_cmd(tmp_path, "--mass", "150,200,250", "--seed", "1,2,3", "--grid",
                     "torque_share=0.3,0.35,0.4,0.45,0.5,0.55")
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, start_new_session=True)
    os.close(slave)
    seen = b""
    try:
        def bar():
            nonlocal seen
            if select.select([master], [], [], 0.1)[0]:
                seen += os.read(master, 4096)
            done = [int(n) for n in re.findall(rb"(\d+)/63", seen)]
            return done and max(done) >= 5
        wait_for(bar, 120.0, interval=0.0, what="the progress bar at a few runs")
        os.killpg(proc.pid, signal.SIGINT)   # as Ctrl-C in the terminal: the whole group
        assert proc.wait(30) == 130
        seen += drain(master)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        os.close(master)
    text = seen.decode(errors="replace")
    assert "Traceback" not in text and "run/s" in text     # runs done, rate, time left
    assert text.rstrip().splitlines()[-1] == ("study: interrupted; the finished runs are in "
                                              "study.csv; the same command resumes the study")
    assert 5 <= len(rows(tmp_path)) < 63
    assert all(r["status"] == "ok" for r in rows(tmp_path))


def kill_mid_study(argv, out, rows_before, kill) -> tuple[int, str]:
    """Run the study `argv`, call kill(pid) once `rows_before` rows are in
    `out`'s table, and let it finish: its exit status and stderr."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        wait_for(lambda: os.path.exists(out / "study.csv") and len(rows(out)) >= rows_before,
                 120.0, 0.05, "the first rows")
        kill(proc.pid)
        _, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.returncode, err


def _grandchildren(pid: int) -> list[int]:
    import psutil
    me = psutil.Process(pid)
    return [p.pid for p in me.children(recursive=True) if p.ppid() != pid]


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_local_worker_killed_mid_study_costs_no_run(tmp_path):
    def kill(pid):  # workers are forked by the forkserver, a child of the study
        workers = wait_for(lambda: _grandchildren(pid), 10.0, what="the worker processes")
        os.kill(workers[0], signal.SIGKILL)
    status, err = kill_mid_study(study_cmd(tmp_path, *KILLED, "--workers", "2"), tmp_path, 4,
                                 kill)
    assert status == 0, err
    table = rows(tmp_path)
    assert len(table) == 36 and all(r["status"] == "ok" for r in table)


class _ThreadPool(executors.LocalPool):
    """The local pool's bookkeeping on threads, where a test can make a run fail."""

    def __init__(self, workers: int):
        self.workers = self.slots = workers
        self.pool = self._new()

    def _new(self):
        return cf.ThreadPoolExecutor(self.workers)

    def close(self, cancel: bool = False) -> None:
        self.pool.shutdown(wait=not cancel, cancel_futures=cancel)


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_run_that_kills_its_worker_each_time_fails_alone_and_the_rest_finish(
        tmp_path, monkeypatch, capsys):
    from concurrent.futures.process import BrokenProcessPool
    real = executors.run_task
    crashes = []

    def task(case):
        if case.mass == 250.0 and case.filter_params.get("torque_share") == 0.3:
            crashes.append(case)
            raise BrokenProcessPool("a worker died")   # what the pool says then
        return real(case)
    monkeypatch.setattr(executors, "run_task", task)
    monkeypatch.setattr(executors, "LocalPool", _ThreadPool)
    assert main(["--out", str(tmp_path), *SMALL]) == 1
    err = capsys.readouterr().err
    assert "study: 1 of 6 runs failed" in err
    assert "feedback 250 kg seed 1" in err and "died 2 times while running it alone" in err
    table = rows(tmp_path)
    assert [r["status"] for r in table].count("ok") == 5
    failed = next(r for r in table if r["status"] == "failed")
    assert failed["mass_kg"] == "250.0" and failed["torque_share"] == "0.3"
    assert len(crashes) == 3   # with the others once, then alone twice


def test_a_failed_unfiltered_run_stops_the_study_naming_it(tmp_path, monkeypatch, capsys):
    real = executors.run_task

    def task(case):
        if case.filter == "off" and case.mass == 150.0:
            return {"status": "failed", "error": "the model refused a step"}
        return real(case)
    monkeypatch.setattr(executors, "run_task", task)
    monkeypatch.setattr(executors, "LocalPool", _ThreadPool)
    assert main(["--out", str(tmp_path), *SMALL]) == 1
    err = capsys.readouterr().err
    assert err.startswith("study: the unfiltered runs failed, against which every run is "
                          "judged: off 150 kg seed 1: the model refused a step")
    assert [r["filter"] for r in rows(tmp_path)] == ["off", "off"]


# ------------------------------------------------------------ optimize

def test_optimize_starts_at_the_settings_and_resumes_to_n_trials(tmp_path, capsys):
    args = ["--out", str(tmp_path), "--mass", "200", "--seed", "1", "--grid",
            "flip_curvature=0.04", "--grid", "trail_c=0.04", "--grid", "T_yaw=0.5"]
    assert main([*args, "--optimize", "3"]) == 0
    first = [r for r in rows(tmp_path) if r["filter"] == "feedback"]
    assert len(first) == 3
    settings = [r for r in first if r["torque_share"] == "0.4" and r["lead_angle"] == "0.5"
                and r["w_max"] == "1.0"]
    assert len(settings) == 1                       # the filter's own settings are a trial
    for r in first:                                 # held where --grid says, searched within
        assert (r["flip_curvature"], r["trail_c"], r["T_yaw"]) == ("0.04", "0.04", "0.5")
        for name in ("w_max", "torque_share", "lead_angle"):
            low, high, _ = SEARCH["feedback"][name]
            assert low <= float(r[name]) <= high
    capsys.readouterr()
    assert main([*args, "--optimize", "5"]) == 0
    assert "6 runs (4 in study.csv already)" in capsys.readouterr().out
    assert len([r for r in rows(tmp_path) if r["filter"] == "feedback"]) == 5


# ------------------------------------------------------------ a real Dask cluster

@pytest.fixture
def cluster():
    with DaskCluster(workers=2) as c:
        yield c


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_study_on_a_dask_cluster_gives_the_local_studys_rows(cluster, small, tmp_path):
    done = subprocess.run(study_cmd(tmp_path, *SMALL, "--dask", cluster.address),
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"on the Dask cluster at {cluster.address} (2 worker threads)" in done.stdout

    def runs(out):
        return {(r["filter"], r["mass_kg"], r["torque_share"]): r["measures_json"]
                for r in rows(out) if r["torque_share"] in ("", "0.3", "0.4")}
    assert runs(tmp_path) == runs(small)
    assert "Register worker" in cluster.log("scheduler")


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_dask_worker_killed_mid_study_costs_no_run(cluster, tmp_path):
    status, err = kill_mid_study(study_cmd(tmp_path, *KILLED, "--dask", cluster.address),
                                 tmp_path, 8, lambda pid: cluster.kill_worker(0))
    assert status == 0, err
    table = rows(tmp_path)
    assert len(table) == 36 and all(r["status"] == "ok" for r in table)


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_runs_whose_dask_worker_dies_are_reported_failed_and_the_rest_kept(tmp_path):
    # a scheduler that gives a task no second worker: a death fails its runs
    with DaskCluster(workers=2, DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES="0") as c:
        status, err = kill_mid_study(study_cmd(tmp_path, *KILLED, "--dask", c.address),
                                     tmp_path, 8, lambda pid: c.kill_worker(0))
    assert status == 1
    table = rows(tmp_path)
    failed = [r for r in table if r["status"] == "failed"]
    assert failed and len(table) == 36
    assert all("the Dask workers running it died" in r["error"] for r in failed)
    assert f"study: {len(failed)} of " in err and "the same command runs them again" in err


def test_a_dask_worker_that_cannot_import_the_workspace_is_named_with_the_fix(tmp_path):
    # a worker started without the devel space sourced: before, it died
    # unpickling the first run and the study said only "has no workers for 30 s"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with DaskCluster(workers=1, worker_env=env) as c:
        done = subprocess.run(study_cmd(tmp_path / "s", "--mass", "150", "--seed", "1",
                                        "--dask", c.address),
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 1, done.stderr
        assert re.match(rf"study: the Dask worker tcp://127\.0\.0\.1:\d+ of {c.address} cannot "
                        r"import the workspace \(ModuleNotFoundError: No module named 'as_mil'\), "
                        r"so it would die on its first run: start every worker from a shell "
                        r"where the workspace is sourced, on this interpreter \(.*\): `source "
                        rf"devel/setup.bash && .*dask worker {c.address}`$", done.stderr), \
            done.stderr
        assert c.workers[0].poll() is None  # asked, not killed: nothing was sent it to run
    assert not (tmp_path / "s" / "study.csv").exists()


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_an_unreachable_scheduler_is_a_clear_error_and_no_table(tmp_path):
    port = free_port()          # nobody listens there
    done = subprocess.run(study_cmd(tmp_path / "s", "--mass", "150", "--seed", "1", "--dask",
                                    f"tcp://127.0.0.1:{port}"),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert done.stderr.startswith(f"study: cannot reach the Dask scheduler at "
                                  f"tcp://127.0.0.1:{port} within 5 s")
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1
    assert not (tmp_path / "s" / "study.csv").exists()


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_peer_that_accepts_and_never_answers_is_no_hang(tmp_path):
    import socket
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(5)
        port = silent.getsockname()[1]
        done = subprocess.run(study_cmd(tmp_path, "--mass", "150", "--seed", "1", "--dask",
                                        f"tcp://127.0.0.1:{port}"),
                              capture_output=True, text=True, timeout=60)
    assert done.returncode == 1
    assert done.stderr == (f"study: the Dask scheduler at tcp://127.0.0.1:{port} did not answer "
                           "within 7 s: is it a Dask scheduler?\n")


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_a_scheduler_lost_mid_study_ends_it_keeping_the_finished_runs(cluster, tmp_path):
    def kill(pid):
        os.killpg(cluster.scheduler.pid, signal.SIGKILL)
    status, err = kill_mid_study(study_cmd(tmp_path, *KILLED, "--dask", cluster.address),
                                 tmp_path, 8, kill)
    assert status == 1
    assert err.strip() == (f"study: the Dask cluster at {cluster.address} lost its scheduler: "
                           "the finished runs are in study.csv; start it again and run the "
                           "study again")
    table = rows(tmp_path)
    assert 8 <= len(table) < 36 and all(r["status"] == "ok" for r in table)


# ------------------------------------------------------------ bad input

@pytest.mark.parametrize("argv, words", [
    (["--grid", "torque_shar=0.3"], "--grid torque_shar: unknown Path Filter parameter "
                                    "'torque_shar'; did you mean torque_share?"),
    (["--grid", "T_phi=0.1"], "--grid T_phi: T_phi is not used by the feedback filter"),
    (["--filter", "paper", "--grid", "torque_share=0.3"], "torque_share is not used by the "
                                                          "paper filter"),
    (["--grid", "estimator=1"], "estimator is the filter's choice (--filter)"),
    (["--grid", "torque_share="], "--grid torque_share: the list is empty"),
    (["--grid", "torque_share=0.3,,0.4"], "--grid torque_share: '0.3,,0.4' has an empty item"),
    (["--grid", "torque_share=0.3,fast"], "--grid torque_share: 'fast' is not a number"),
    (["--grid", "torque_share=1.5"], "--grid torque_share: 1.5 is invalid: it must be in (0, 1]"),
    (["--grid", "lead_angle=nan"], "--grid lead_angle: nan is invalid: it must be in (0, 1.5708)"),
    (["--grid", "w_max=1,1"], "--grid w_max: 1 is listed twice"),
    (["--grid", "w_max=1", "--grid", "w_max=2"], "--grid w_max: given twice"),
    (["--grid", "w_max"], "--grid 'w_max': expected NAME=V1,V2,..."),
    (["--grid", "x_c=0.01"], "parameter x_c = 0.01 is invalid: |x_c| must exceed trail_c"),
    (["--mass", "150,0"], "argument --mass: 0 is invalid: it must be a number in (0, 2000] kg"),
    (["--mass", "150,1e400"], "argument --mass: 1e400 is invalid: it must be a number in (0, "),
    (["--mass", "nan"], "argument --mass: nan is invalid: it must be a number in (0, 2000] kg"),
    (["--mass", "150,abc"], "argument --mass: 'abc' is not a number in (0, 2000] kg"),
    (["--mass", ""], "argument --mass: the list is empty"),
    (["--seed", "1,-2"], "argument --seed: -2 is invalid: it must be an integer >= 0"),
    (["--seed", "1.5"], "argument --seed: '1.5' is not an integer >= 0"),
    (["--seed", "0x10"], "argument --seed: '0x10' is not an integer >= 0"),
    (["--optimize", "0"], "argument --optimize: 0 is invalid: it must be a number of trials"),
    (["--optimize", "2", "--grid", "w_max=1", "--grid", "trail_c=0.04", "--grid",
      "torque_share=0.4", "--grid", "lead_angle=0.5", "--grid", "flip_curvature=0.04",
      "--grid", "T_yaw=0.5"], "--optimize: --grid fixes every parameter the optimiser searches"),
    (["--grid", "w_max=" + ",".join(str(1 + i) for i in range(200)), "--grid",
      "torque_share=" + ",".join(str((1 + i) / 200) for i in range(200))],
     "--grid: 40000 parameter sets x 3 masses x 3 seeds are 360000 runs; at most 100000"),
    (["--workers", "0"], "argument --workers: 0 is invalid: it must be a whole number from 1"),
    (["--dask", "localhost:8786"], "--dask 'localhost:8786': expected a scheduler address "
                                   "tcp://HOST:PORT"),
    (["--dask", "tcp://127.0.0.1:8786", "--workers", "2"], "--workers and --dask: choose one"),
    (["--filter", "off"], "argument --filter: invalid choice: 'off'"),
    (["--scenario", "S_NONE"], "argument --scenario: invalid choice: 'S_NONE'"),
])
def test_a_usage_error_is_one_line_naming_the_option(argv, words, tmp_path, capsys):
    assert main(["--out", str(tmp_path / "s"), *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("study: error: ")
    assert words in err
    assert not (tmp_path / "s").exists()


def test_out_must_be_a_folder(tmp_path, capsys):
    (tmp_path / "f").write_text("")
    assert main(["--out", str(tmp_path / "f")]) == 2
    assert "argument --out: " in capsys.readouterr().err
    assert main([]) == 2
    assert "the following arguments are required: --out" in capsys.readouterr().err


def test_the_grid_of_the_library_refuses_like_the_command():
    with pytest.raises(StudyError, match="did you mean lead_angle"):
        grid_values("feedback", ["lead_angel=0.3"])
    with pytest.raises(StudyError, match="unknown filter 'fmu'"):
        StudySpec(out="x", filter="fmu").check()


def test_yaml_floats_read_back_as_the_same_floats():
    for value in (1e-05, 0.4, 1.0, 2.5e-12, 123456789.0, 1e22, 0.1 + 0.2):
        text = yaml_float(value)
        assert yaml.safe_load(f"x: {text}")["x"] == value and isinstance(
            yaml.safe_load(f"x: {text}")["x"], float), text


# ------------------------------------------------------------ the programs and best.yaml

def test_rosrun_study_and_the_console_script_run_the_same_command():
    for argv in (["rosrun", "as_mil", "study", "--help"], ["devkit_study", "--help"]):
        out = subprocess.run(argv, capture_output=True, text=True, check=True).stdout
        assert "--optimize" in out and "--dask" in out and "Exit status" in out


def test_path_filter_node_loads_best_yaml_and_takes_every_key(small, ros_master):
    best = yaml.safe_load((small / "best.yaml").read_text())
    devkit = ROOT / "src/path_filter/config/devkit.yaml"
    env = ros_master.child_env()
    for path in (devkit, small / "best.yaml"):
        subprocess.run(["rosparam", "load", str(path), "/pf_best"], env=env, check=True,
                       timeout=30)
    try:
        with Node(ros_master, ["rosrun", "path_filter", "path_filter_node",
                               "__name:=pf_best"]) as node:
            wait_for(lambda: "published per command" in node.output(), 30.0, what="node ready")
            text = node.output()
        assert "unknown parameter" not in text and "[FATAL]" not in text
        assert "estimator measured" in text
        for key, value in best.items():
            if key != "estimator":
                assert f"{key}={value:g}" in text, key
    finally:
        import rospy
        rospy.delete_param("/pf_best")
