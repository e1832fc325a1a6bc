"""Files that are not whole bags, and command lines a careless user types:
each gets its own message, one line, and the documented exit status; the
`rosbag reindex` hint only where reindexing helps, and a reindexed bag (a
.bag.active among them) reads."""
from __future__ import annotations

import glob
import os
import pathlib
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest
from synthetic import write_bag

from conftest import ROOT
from devkit_analysis.analysis import Vehicle, analyse_run
from devkit_analysis.bagio import read_bag
from devkit_analysis.cli import main
from devkit_analysis.errors import BagError
from rosharness import Node, wait_for

# The CLI's plots are drawn, not rendered (tests/conftest.py's _plots): the
# tests here check which plots it writes, not their pixels; those of
# test_analysis.py render them.
pytestmark = pytest.mark.plots("unrendered")

REFERENCE_ON = min(glob.glob(str(ROOT / "bags/reference/*filter-on*.bag")))
REINDEX = "rosbag reindex"


def reindex(path) -> None:
    subprocess.run(["rosbag", "reindex", str(path)], check=True, capture_output=True, timeout=120)


def refusal(path) -> str:
    with pytest.raises(BagError) as caught:
        read_bag(str(path))
    return str(caught.value)


def unindexed(path) -> None:
    """Make `path` what rosbag record leaves when killed: its chunks, no index
    (index_pos 0 in the header, the index records cut off)."""
    data = bytearray(pathlib.Path(path).read_bytes())
    k = data.index(b"index_pos=") + len(b"index_pos=")
    index_pos = int.from_bytes(data[k:k + 8], "little")
    data[k:k + 8] = bytes(8)
    pathlib.Path(path).write_bytes(data[:index_pos])


def test_each_non_bag_gets_its_own_message(tmp_path):
    (tmp_path / "empty.bag").write_bytes(b"")
    (tmp_path / "notes.bag").write_text("a text file\n")
    (tmp_path / "folder.bag").mkdir()
    (tmp_path / "ros2").mkdir()
    (tmp_path / "ros2" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    (tmp_path / "v1.bag").write_bytes(b"#ROSBAG V1.2\n" + bytes(100))
    expected = {
        "empty.bag": "is empty (0 bytes): nothing was recorded into it",
        "notes.bag": "is not a ROS 1 bag (it does not begin with '#ROSBAG V2.0')",
        "folder.bag": f"is a folder, not a bag; for the bags in it give {tmp_path}/folder.bag/*.bag",
        "ros2": "is a ROS 2 bag (a folder with metadata.yaml); only ROS 1 bags are read",
        "v1.bag": "is a bag of format version 1.2; only version 2.0 (ROS 1) is read",
        "missing.bag": "no such file",
    }
    for name, message in expected.items():
        text = refusal(tmp_path / name)
        assert text == f"{tmp_path / name}: {message}"
        assert REINDEX not in text


@pytest.mark.parametrize("size, message", [
    (0, "is empty (0 bytes): nothing was recorded into it"),
    (10, "is a bag cut short within its first line (10 bytes): it holds no message"),
    (2000, "is a bag cut short within its header (2000 bytes): it holds no message"),
])
def test_a_reference_bag_cut_before_its_first_chunk(tmp_path, size, message):
    cut = tmp_path / "cut.bag"
    shutil.copy(REFERENCE_ON, cut)
    subprocess.run(["truncate", "-s", str(size), str(cut)], check=True)
    assert refusal(cut) == f"{cut}: {message}"


@pytest.fixture(scope="module")
def reference_run():
    return analyse_run(read_bag(REFERENCE_ON), Vehicle())


def cut_inside_the_chunk_at(path: str, after: float | None) -> int:
    """A size that cuts `path` inside its chunk that holds the time `after`
    seconds past the bag's start (None: its first chunk), keeping every
    chunk before it whole."""
    from rosbags.rosbag1 import Reader
    with Reader(path) as reader:
        chunks = list(reader.chunk_infos)  # the reader empties its own on close
    start = min(c.start_time for c in chunks)
    cut_at = chunks[0] if after is None else next(
        c for c in chunks if c.end_time - start > after * 1e9)
    return cut_at.pos + 100


# the segments of the reference run: forward from 2.0 s, the turn from 8.0 s,
# forward from 14.0 s, backward from 20.0 s, forward from 26.0 s (each 6 s);
# a cut at 17 s keeps 2 whole, one at 29 s keeps 4, one in the first chunk none
@pytest.mark.parametrize("after, whole", [(None, 0), (17.0, 2), (29.0, 4)])
def test_a_reference_bag_cut_in_its_chunks(tmp_path, reference_run, after, whole):
    """Cut with truncate: the hint to reindex; reindexed, the segments before
    the cut have the numbers of the whole bag, the one at the cut is incomplete,
    the ones after are not there."""
    size = cut_inside_the_chunk_at(REFERENCE_ON, after)
    cut = tmp_path / "devkit_200kg_filter-on_cut.bag"
    shutil.copy(REFERENCE_ON, cut)
    subprocess.run(["truncate", "-s", str(size), str(cut)], check=True)
    text = refusal(cut)
    assert text.startswith(f"{cut}: is a bag cut short at {size} bytes: its index, which began "
                           f"at byte ")
    assert text.endswith(f"'rosbag reindex {cut}' rebuilds the index from its complete chunks")
    reindex(cut)
    run = analyse_run(read_bag(str(cut)), Vehicle())
    assert [m.complete for m in run.metrics] == [True] * whole + ([False] if whole else [])
    for m, full in zip(run.complete, reference_run.metrics, strict=False):
        assert (m.kind, m.peak_current_left_A, m.rms_current_A) == \
            (full.kind, full.peak_current_left_A, full.rms_current_A)
    if whole:
        assert "/velDes is still moving at its last message" in run.metrics[-1].incomplete[0]
    else:
        assert run.bag.problems == [(f"{cut}: holds no message of /velDes, /velDesFil, "
                                     f"/engine_data or /sim_truth: nothing to analyse")]
    # the copy rosbag reindex keeps is named for what it is
    assert refusal(tmp_path / "devkit_200kg_filter-on_cut.orig.bag").endswith(
        f"is the unindexed original that rosbag reindex keeps; read the reindexed {cut}")


def test_an_unindexed_bag_active_reads_once_reindexed(tmp_path, reference_run, capsys):
    """The reference bag as rosbag record leaves it when killed between two
    chunks: the chunks (with their connection records), no index, .bag.active."""
    active = tmp_path / "devkit_200kg_filter-on_x.bag.active"
    shutil.copy(REFERENCE_ON, active)
    unindexed(active)
    text = refusal(active)
    assert text == (f"{active}: is a bag without its index (if rosbag record is still writing "
                    f"it, wait until it ends): its recording did not end cleanly (rosbag record "
                    f"killed, the machine stopped, or a cut copy); 'rosbag reindex {active}' "
                    f"rebuilds the index from its complete chunks")
    assert main([str(active), "--out", str(tmp_path / "o")]) == 2
    assert text in capsys.readouterr().err
    reindex(active)
    run = analyse_run(read_bag(str(active)), Vehicle())
    assert run.bag.name == "devkit_200kg_filter-on_x" and run.facts["filter"] is True
    assert [m.complete for m in run.metrics] == [True] * 5
    assert [(m.kind, m.peak_current_left_A) for m in run.metrics] == \
        [(m.kind, m.peak_current_left_A) for m in reference_run.metrics]
    assert main([str(active), "--out", str(tmp_path / "o")]) == 0


def test_rosbag_record_killed_with_kill_9(ros_master, tmp_path):
    """A real .bag.active: rosbag record (1 kB chunks) killed with SIGKILL while
    the test publishes a constant command; reindexed, it holds that command."""
    import rospy
    from geometry_msgs.msg import TwistStamped
    pub = rospy.Publisher("/velDes", TwistStamped, queue_size=10)
    stem = tmp_path / "killed"
    with Node(ros_master, ["rosbag", "record", "--chunksize=1", "-O", f"{stem}.bag",
                           "/velDes"]) as rec:
        active = f"{stem}.bag.active"

        def recorded_some():
            msg = TwistStamped()
            msg.header.stamp = rospy.Time.now()
            msg.twist.linear.x = 0.25
            pub.publish(msg)
            rospy.sleep(0.01)
            return os.path.exists(active) and os.path.getsize(active) > 20_000
        wait_for(recorded_some, 60.0, interval=0.0, what="rosbag record to write 20 kB")
        os.killpg(rec.process.pid, signal.SIGKILL)
        rec.process.wait(10)
    pub.unregister()
    assert REINDEX in refusal(active)
    reindex(active)
    bag = read_bag(active)
    v = bag.topics["/velDes"]["v"]
    assert len(v) > 10 and np.all(v == 0.25)
    assert bag.problems == [(f"{active}: no /engine_data (nor /engine-data): without the "
                             f"engine data this bag cannot be analysed")]


# ------------------------------------------------------------------ command line

@pytest.fixture
def good(tmp_path):
    path = tmp_path / "devkit_200kg_filter-off_g.bag"
    write_bag(path, filtered=False)
    return str(path)


def status_of(argv: list[str]) -> int:
    """main's exit status, whether it returns it or argparse exits with it."""
    try:
        return main(argv)
    except SystemExit as done:
        return done.code if isinstance(done.code, int) else 1


@pytest.mark.parametrize("argv, message", [
    (["--gear", "0"], "argument --gear: 0 is invalid: it must be a finite number > 0"),
    (["--gear", "-20"], "argument --gear: -20 is invalid: it must be a finite number > 0"),
    (["--wheel-radius", "nan"], "argument --wheel-radius: nan is invalid: it must be a finite "
                                "number > 0"),
    (["--gauge", "inf"], "argument --gauge: inf is invalid: it must be a finite number > 0"),
    (["--torque-limit", "1e400"], "argument --torque-limit: 1e400 is invalid: it must be a "
                                  "finite number > 0"),
    (["--torque-per-ampere", "-0"], "argument --torque-per-ampere: -0 is invalid: it must be a "
                                    "finite number > 0"),
    (["--gear", "abc"], "argument --gear: 'abc' is not a finite number > 0"),
    (["--gear", "0x10"], "argument --gear: '0x10' is not a finite number > 0"),
    (["--jobs", "0"], "argument --jobs: 0 is invalid: it must be a whole number >= 1 (see "
                     "analyze_bags --help)"),
    (["--jobs", "two"], "argument --jobs: 'two' is not a whole number >= 1 (see analyze_bags "
                        "--help)"),
    (["--max-gap", "-1"], ("argument --max-gap: -1 is invalid: it must be a finite number > 0 "
                           "(see analyze_bags --help)")),
    (["--max-gap", "inf"], ("argument --max-gap: inf is invalid: it must be a finite number > 0 "
                            "(see analyze_bags --help)")),
    (["--time", "wall"], ("argument --time: invalid choice: 'wall' (choose from 'header', "
                          "'record') (see analyze_bags --help)")),
    (["--out", ""], ("argument --out: an empty name is no folder (for this folder, give .) "
                     "(see analyze_bags --help)")),
])
def test_bad_options_are_one_line_and_exit_2(tmp_path, good, capsys, argv, message):
    status = status_of([good, "--out", str(tmp_path / "o"), *argv])
    if "(see analyze_bags --help)" not in message:
        message += " (see analyze_bags --help)"
    assert status == 2 and capsys.readouterr().err == f"analyze_bags: {message}\n"
    assert not (tmp_path / "o").exists()       # refused before anything is written


def test_bad_paths_are_one_line_and_exit_2(tmp_path, good, capsys):
    afile = tmp_path / "afile"
    afile.write_text("x")
    cases = [
        ([good, "--out", str(afile)],
         f"--out {afile}: is a file; give a folder (it is created if missing)"),
        ([good, "--out", str(afile / "sub")], f"--out {afile / 'sub'}: cannot be created: "),
        ([str(tmp_path / "nope.bag"), "--out", str(tmp_path / "o")],
         f"{tmp_path / 'nope.bag'}: no such file"),
        ([str(tmp_path / "*.nothing"), "--out", str(tmp_path / "o")],
         f"{tmp_path / '*.nothing'}: matches no file"),
    ]
    for argv, message in cases:
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"analyze_bags: {message}") and err.count("\n") == 1, err


def test_a_quoted_glob_is_expanded_and_a_bag_counts_once(tmp_path, good, capsys):
    assert main([str(tmp_path / "*.bag"), good, "--out", str(tmp_path / "o")]) == 0
    assert "1 bags, 0 unreadable; 2 segments, 2 whole" in capsys.readouterr().err


def test_two_bags_of_one_name_keep_their_topic_csvs_apart(tmp_path, capsys):
    for folder, scale in (("a", 1.0), ("b", 0.5)):
        (tmp_path / folder).mkdir()
        write_bag(tmp_path / folder / "run.bag", filtered=False, scale=scale)
    out = tmp_path / "o"
    assert main([str(tmp_path / "*" / "run.bag"), "--out", str(out), "--jobs", "2"]) == 0
    assert f"note: {tmp_path / 'b' / 'run.bag'}: a bag of the same name came before" in \
        capsys.readouterr().err
    first = np.loadtxt(out / "topics" / "run_engine_data.csv", delimiter=",", skiprows=1)
    second = np.loadtxt(out / "topics" / "run_2_engine_data.csv", delimiter=",", skiprows=1)
    # column 3 is current_left: 2 A forward in a, half of it in b
    assert first[150, 3] == 2.0 and second[150, 3] == 1.0


def two_runs(tmp_path, on_name: str = "devkit_200kg_filter-on_q.bag"):
    """A run without the filter at 200 kg and one with it (half the currents),
    and the --out folder."""
    off, on = tmp_path / "devkit_200kg_filter-off_q.bag", tmp_path / on_name
    write_bag(off, filtered=False)
    write_bag(on, scale=0.5)
    return off, on, tmp_path / "o"


def test_plots_of_an_earlier_analysis_do_not_stay(tmp_path, capsys):
    off, on, out = two_runs(tmp_path)
    assert main([str(off), str(on), "--out", str(out)]) == 0
    turn = out / "plots" / "fig12_currents_200kg_turn_cw_after_forward.png"
    assert turn.exists()
    # the same bags cut at 5 s, in the turn: no whole turn left in either, no plot of it
    for path, scale in ((off, 1.0), (on, 0.5)):
        path.unlink()
        write_bag(path, filtered="off" not in path.name, scale=scale, duration=5.0)
    assert main([str(off), str(on), "--out", str(out)]) == 1
    assert not turn.exists()
    assert (out / "plots" / "fig12_currents_200kg_forward.png").exists()
    capsys.readouterr()


def test_topic_csvs_of_an_earlier_analysis_do_not_stay_but_others_files_do(tmp_path, capsys):
    off, on, out = two_runs(tmp_path)
    assert main([str(off), str(on), "--out", str(out)]) == 0
    mine = out / "topics" / "notes.txt"
    mine.write_text("a user's file")
    assert sorted(p.name for p in (out / "topics").glob(f"{on.stem}_*.csv"))
    assert main([str(off), "--out", str(out)]) == 0
    assert not list((out / "topics").glob(f"{on.stem}_*.csv"))
    assert list((out / "topics").glob(f"{off.stem}_*.csv")) and mine.exists()
    capsys.readouterr()


def test_a_filtered_run_without_its_unfiltered_one_says_it_has_no_ratios(tmp_path, capsys):
    off, on, out = two_runs(tmp_path, "run_filter-on_q.bag")
    assert main([str(off), str(on), "--out", str(out)]) == 0
    line = (f"{on}: no ratios: no run without the filter of an unknown mass (its name has no "
            "'<mass>kg'); runs without it are at 200 kg")
    assert f"note: {line}" in capsys.readouterr().err
    assert f"No ratios:\n\n- {line}\n" in (out / "ratios.md").read_text()


def test_an_out_folder_whose_plots_is_a_file_names_it(tmp_path, good, capsys):
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "plots").write_text("x")
    assert main([good, "--out", str(tmp_path / "o")]) == 2
    assert capsys.readouterr().err == (f"analyze_bags: --out {tmp_path / 'o'}: "
                                       f"{tmp_path / 'o' / 'plots'} is a file; the plots are "
                                       "written into a folder of that name: move it, or give "
                                       "another --out\n")


def test_no_arguments_and_a_run_without_motion(tmp_path, capsys):
    assert status_of([]) == 2
    assert capsys.readouterr().err == ("analyze_bags: the following arguments are required: bags "
                                       "(see analyze_bags --help)\n")
    still = tmp_path / "still.bag"
    write_bag(still, duration=0.9, filtered=False)        # the commands start at 1 s
    assert main([str(still), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert f"note: {still}: /velDes never asks for motion (|v| and |w| at most 0.01): no " \
           f"segment" in err and "exit status 2 (nothing analysable)" in err


def test_the_exit_status_is_in_the_help():
    done = subprocess.run([str(ROOT / "devel/lib/devkit_analysis/analyze_bags"), "--help"],
                          capture_output=True, text=True, timeout=60, check=False)
    assert done.returncode == 0
    assert "exit status:\n  0  every bag read and every segment analysed whole" in done.stdout
    assert "  2  nothing analysable" in done.stdout


def test_ctrl_c_mid_run_is_one_line(tmp_path):
    """SIGINT while the workers read: exit 130 and one line, no traceback."""
    for k in range(24):
        shutil.copy(REFERENCE_ON, tmp_path / f"devkit_{100 + k}kg_filter-on_{k}.bag")
    out = tmp_path / "o"
    process = subprocess.Popen([sys.executable, str(ROOT / "devel/lib/devkit_analysis/"
                                                         "analyze_bags"),
                                *sorted(glob.glob(str(tmp_path / "*.bag"))), "--out", str(out),
                                "--jobs", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, start_new_session=True)
    try:
        wait_for(lambda: list((out / "topics").glob("*.csv")), 60.0, what="a first bag read")
        os.killpg(process.pid, signal.SIGINT)
        _, err = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    assert process.returncode == 130, err
    assert err == f"analyze_bags: interrupted; the tables in --out {out} are not (all) written\n"


def analysed_once(tmp_path):
    """An unfiltered bag analysed into tmp_path/o: (the bag, --out)."""
    off = tmp_path / "devkit_200kg_filter-off_q.bag"
    write_bag(off, filtered=False)
    out = tmp_path / "o"
    assert main([str(off), "--out", str(out)]) == 0
    return off, out


def test_a_users_csv_named_like_a_bags_topics_stays(tmp_path, capsys):
    off, out = analysed_once(tmp_path)
    mine = out / "topics" / f"{off.stem}_my_notes.csv"
    mine.write_text("a user's file")
    assert main([str(off), "--out", str(out)]) == 0
    assert main([str(off), "--out", str(out)]) == 0
    assert mine.read_text() == "a user's file"
    capsys.readouterr()


def test_a_hand_made_list_removes_nothing_outside_topics(tmp_path, capsys):
    off, out = analysed_once(tmp_path)
    victims = [tmp_path / "victim.csv", out / "victim.csv", out / "plots" / "victim.csv"]
    for victim in victims:
        victim.write_text("not analyze_bags'")
    (out / "topics" / "link.csv").symlink_to(tmp_path / "victim.csv")
    (out / "topics" / "sub").mkdir()
    listed = [f"../{tmp_path.name}/victim.csv", str(tmp_path / "victim.csv"), "victim.csv",
              "topics/../victim.csv", "topics/../plots/victim.csv", "topics/sub",
              "topics/link.csv"]
    (out / ".analyze_bags_topics").write_bytes(
        "\n".join(listed).encode() + b"\ntopics/\xff\xfe.csv\n\x00\n")
    assert main([str(off), "--out", str(out)]) == 0
    assert all(v.read_text() == "not analyze_bags'" for v in victims)
    assert (out / "topics" / "sub").is_dir()
    assert not (out / "topics" / "link.csv").is_symlink()   # in topics/ and listed: ours
    err = capsys.readouterr().err
    assert "Traceback" not in err and "exit status 0" in err, err


def test_a_bag_whose_name_is_not_utf8_is_analysed_and_its_csvs_removed(tmp_path, capsys):
    odd = pathlib.Path(os.fsdecode(bytes(tmp_path) + b"/devkit_200kg_filter-off_\xff.bag"))
    write_bag(odd, filtered=False)
    other = tmp_path / "devkit_200kg_filter-off_q.bag"
    write_bag(other, filtered=False)
    out = tmp_path / "o"
    assert main([str(odd), "--out", str(out)]) == 0
    assert list((out / "topics").glob("devkit_200kg_filter-off_\ufffd_*.csv"))
    assert "| devkit_200kg_filter-off_\ufffd | 0 |" in (out / "summary.md").read_text()
    assert main([str(other), "--out", str(out)]) == 0
    assert not list((out / "topics").glob("devkit_200kg_filter-off_\ufffd_*.csv"))
    capsys.readouterr()


def test_an_interrupted_call_leaves_no_csv_unlisted(tmp_path, capsys, monkeypatch):
    from devkit_analysis import cli
    off = tmp_path / "devkit_200kg_filter-off_q.bag"
    other = tmp_path / "devkit_250kg_filter-off_q.bag"
    write_bag(off, filtered=False)
    write_bag(other, filtered=False)
    out = tmp_path / "o"
    analyse_all = cli.analyse_all

    def interrupted(jobs, n_jobs):
        analyse_all(jobs, n_jobs)   # the CSVs written, then Ctrl-C
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "analyse_all", interrupted)
    assert main([str(off), "--out", str(out)]) == 130
    assert list((out / "topics").glob(f"{off.stem}_*.csv"))
    monkeypatch.setattr(cli, "analyse_all", analyse_all)
    assert main([str(other), "--out", str(out)]) == 0
    assert not list((out / "topics").glob(f"{off.stem}_*.csv"))
    capsys.readouterr()


def test_a_second_call_into_one_out_while_the_first_runs_is_refused(tmp_path, capsys):
    from devkit_analysis import cli
    off, out = analysed_once(tmp_path)
    held = cli.lock_output(out)   # as the first call holds it
    try:
        capsys.readouterr()
        assert main([str(off), "--out", str(out)]) == 2
        assert capsys.readouterr().err == (f"analyze_bags: --out {out}: another analyze_bags is "
                                           "writing into it; wait for its end, or give another "
                                           "--out\n")
    finally:
        os.close(held)
    assert main([str(off), "--out", str(out)]) == 0
    capsys.readouterr()


def test_a_listed_csv_that_cannot_be_removed_is_named(tmp_path, capsys, monkeypatch):
    off, out = analysed_once(tmp_path)
    capsys.readouterr()

    def refused(self, missing_ok=False):
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(pathlib.Path, "unlink", refused)   # a read-only --out
    assert main([str(off), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"analyze_bags: cannot write into --out {out}: {out}/topics/") and \
        err.endswith(".csv of the last analysis cannot be removed: Permission denied\n"), err


def test_an_out_on_a_file_system_without_locks_is_written_all_the_same(tmp_path, capsys,
                                                                        monkeypatch):
    from devkit_analysis import cli

    def no_locks(fd, operation):
        raise OSError(37, "No locks available")
    monkeypatch.setattr(cli.fcntl, "flock", no_locks)
    off, out = analysed_once(tmp_path)
    assert (out / "summary.md").is_file()
    capsys.readouterr()
