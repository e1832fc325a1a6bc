"""`calibrate` as a user runs it, on bag files written from MiL-made truth
(milbags): what it writes, what it says of bad input and its exit status,
resuming from its replays, and replaying on a real Dask scheduler."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml
from milbags import BAG_START, TRUTH, drive, truth_bag, write_bag, write_foreign_bag

from as_mil.calibrate_cli import main
from as_sim import PlantParams
from daskharness import DaskCluster

# The plots are drawn, not rendered (tests/conftest.py's _plots), but in the
# test that is about them.
pytestmark = pytest.mark.plots("unrendered")
NAMES = ("K_p", "k_t")
TRUTH_2 = {n: TRUTH[n] for n in NAMES}


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    """Short runs (one drive from rest, 6 s) of a vehicle whose K_p and k_t
    are the truth's, as bag files."""
    folder = tmp_path_factory.mktemp("bags")
    params = PlantParams().with_overrides(m=200.0, **TRUTH_2)
    good = truth_bag(drive(), 200.0, params, seed=3,
                     name="drive_200kg_filter-off.bag")
    out = {"good": write_bag(good, str(folder / "drive_200kg_filter-off.bag")),
           "foreign": write_foreign_bag(good, str(folder / "theirs_200kg_filter-off.bag"))}
    other = truth_bag(drive(), 200.0, params, seed=4,
                      name="again_200kg_filter-off.bag")
    out["other"] = write_bag(other, str(folder / "again_200kg_filter-off.bag"))
    no_engine = truth_bag(drive(), 200.0, params)
    del no_engine.topics["/engine_data"]
    out["no_engine"] = write_bag(no_engine, str(folder / "noengine_200kg_filter-off.bag"))
    # the whole S_REV: cut in its backward segment, and with a gap in its engine data
    full = truth_bag("S_REV", 200.0, params, seed=5, name="rev_200kg_filter-off.bag")
    out["cut"] = write_bag(full, str(folder / "cut_200kg_filter-off.bag"),
                           until=BAG_START + 9.0)
    out["gap"] = write_bag(full, str(folder / "gap_200kg_filter-off.bag"),
                           drop={"/engine_data": (BAG_START + 8.0, BAG_START + 8.6)})
    return out


def calibrate(capsys, *argv: str) -> tuple[int, str, str]:
    status = main([*argv, "--workers", "1"] if "--dask" not in argv else list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def fitted(out_dir) -> dict:
    with open(os.path.join(out_dir, "plant.yaml")) as f:
        return yaml.safe_load(f)


@pytest.mark.plots("rendered")
def test_a_bag_in_gives_the_calibrated_plant_the_report_and_the_plots(bags, tmp_path, capsys):
    out = tmp_path / "cal"
    status, text, err = calibrate(capsys, bags["good"], "--out", str(out), "--fit", "K_p",
                                  "--fit", "k_t")
    assert status == 0, err
    values = fitted(out)
    assert set(values) == set(NAMES)
    for name in NAMES:
        assert values[name] == pytest.approx(TRUTH_2[name], rel=0.05)
    # the YAML is one the plant (and so devkit.launch plant_params:=) reads
    assert PlantParams.from_yaml(str(out / "plant.yaml")).K_p == values["K_p"]
    report = (out / "report.md").read_text()
    assert "| K_p |" in report and "| yes |" in report
    assert "current RMS error, calibrated" in report
    assert list((out / "plots").glob("drive_200kg_filter-off_segment0_forward.png"))
    assert "K_p" in text


def test_the_same_command_again_takes_its_replays_from_the_folder(bags, tmp_path, capsys):
    out = tmp_path / "cal"
    argv = (bags["good"], "--out", str(out), "--fit", "K_p", "--fit", "k_t")
    assert calibrate(capsys, *argv)[0] == 0
    first = fitted(out)
    replays = len(os.listdir(out / "replays"))
    assert calibrate(capsys, *argv)[0] == 0
    assert fitted(out) == first
    assert len(os.listdir(out / "replays")) == replays  # none run again
    assert "0 run" in (out / "report.md").read_text().split("\n")[2].replace("(", "")


def test_a_parameter_that_does_not_exist_is_a_usage_error(bags, tmp_path, capsys):
    status, _, err = calibrate(capsys, bags["good"], "--out", str(tmp_path / "x"), "--fit",
                               "K_pp")
    assert status == 2
    assert "--fit K_pp: no plant parameter of that name; did you mean K_p" in err
    status, _, err = calibrate(capsys, bags["good"], "--out", str(tmp_path / "x"), "--set",
                               "mu_bor=0.5")
    assert status == 2 and "mu_bor" in err and "did you mean mu_bore" in err
    assert not (tmp_path / "x").exists()


def test_a_mass_the_bags_name_contradicts_is_a_usage_error(bags, tmp_path, capsys):
    status, _, err = calibrate(capsys, bags["good"], "--out", str(tmp_path / "x"), "--mass",
                               "250")
    assert status == 2
    assert "its name says 200 kg, --mass says 250 kg" in err
    assert os.path.basename(bags["good"]) in err


def test_a_bag_without_engine_data_is_left_out_and_alone_fits_nothing(bags, tmp_path, capsys):
    status, _, err = calibrate(capsys, bags["no_engine"], "--out", str(tmp_path / "x"))
    assert status == 2
    assert "no /engine_data" in err and "noengine_200kg_filter-off.bag" in err
    assert not (tmp_path / "x" / "plant.yaml").exists()
    status, _, err = calibrate(capsys, bags["no_engine"], bags["good"], "--out",
                               str(tmp_path / "y"), "--fit", "K_p", "--fit", "k_t")
    assert status == 1
    assert "noengine_200kg_filter-off.bag" in err and "left out of the fit" in err
    assert (tmp_path / "y" / "plant.yaml").exists()


@pytest.mark.parametrize("which, words", [("cut", "still moving at its last message"),
                                          ("gap", "/engine_data: no message from")])
def test_a_cut_bag_or_a_gap_leaves_its_segment_out_and_says_so(bags, which, words, tmp_path,
                                                               capsys):
    out = tmp_path / which
    status, _, err = calibrate(capsys, bags[which], "--out", str(out), "--fit", "K_p",
                               "--fit", "k_t")
    assert status == 1
    assert words in err and "backward after forward" in err
    report = (out / "report.md").read_text()
    assert "## Left out of the fit" in report and words in report
    values = fitted(out)  # the forward segment before it is fitted all the same
    assert values["K_p"] == pytest.approx(TRUTH_2["K_p"], rel=0.05)


def test_a_dask_address_that_is_no_address_is_a_usage_error(bags, tmp_path, capsys):
    status, _, err = calibrate(capsys, bags["good"], "--out", str(tmp_path / "x"), "--dask",
                               "localhost")
    assert status == 2 and "expected a scheduler address" in err


@pytest.mark.slow  # worker processes or a Dask cluster, killed or lost on purpose
def test_the_replays_run_on_a_dask_scheduler_with_the_same_result(bags, tmp_path, capsys):
    argv = (bags["good"], bags["other"], "--fit", "K_p", "--fit", "k_t")
    assert calibrate(capsys, *argv, "--out", str(tmp_path / "local"))[0] == 0
    with DaskCluster(workers=2) as cluster:
        status, text, err = calibrate(capsys, *argv, "--out", str(tmp_path / "dask"), "--dask",
                                      cluster.address)
    assert status == 0, err
    assert "the Dask cluster at" in text or "the Dask cluster at" in err
    assert fitted(tmp_path / "dask") == fitted(tmp_path / "local")


def test_the_installed_command_runs_and_says_its_usage(tmp_path):
    done = subprocess.run([sys.executable, "-m", "as_mil.calibrate_cli", "--help"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and "calibrate BAG... --out DIR" in done.stdout
    done = subprocess.run(["rosrun", "as_mil", "calibrate", str(tmp_path / "none.bag"),
                           "--out", str(tmp_path / "o")], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 2 and "none.bag: no such file" in done.stderr


FOREIGN = ["--topic", "/velDes=/cmd_vel", "--topic", "/engine_data=/motors",
           "--field", "/engine_data:speed_left=left_rad_s",
           "--field", "/engine_data:speed_right=right_rad_s",
           "--field", "/engine_data:current_left=left_amps",
           "--field", "/engine_data:current_right=right_amps",
           "--speed-unit", "rad/s", "--speed-at", "wheel"]


def test_a_bag_that_is_not_ours_reads_through_its_topic_and_field_mapping(bags, tmp_path,
                                                                          capsys):
    fit = ("--fit", "K_p", "--fit", "k_t")
    assert calibrate(capsys, bags["good"], "--out", str(tmp_path / "ours"), *fit)[0] == 0
    status, _, err = calibrate(capsys, bags["foreign"], "--out", str(tmp_path / "theirs"), *fit,
                               *FOREIGN)
    assert status == 0, err
    ours, theirs = fitted(tmp_path / "ours"), fitted(tmp_path / "theirs")
    for name in NAMES:  # the same samples, but for the rad/s <-> rpm rounding
        assert theirs[name] == pytest.approx(ours[name], rel=1e-6)
    # without the mapping the bag holds none of our topics
    status, _, err = calibrate(capsys, bags["foreign"], "--out", str(tmp_path / "x"), *fit)
    assert status == 2 and "holds no message of /velDes" in err


def test_a_mapped_field_the_messages_lack_or_a_topic_not_ours_is_named(bags, tmp_path, capsys):
    bad = [*FOREIGN[:-4], "--field", "/engine_data:current_left=left_amp"]
    status, _, err = calibrate(capsys, bags["foreign"], "--out", str(tmp_path / "x"), *bad)
    assert status == 2 and "/motors: its messages have no field left_amp" in err
    status, _, err = calibrate(capsys, bags["foreign"], "--out", str(tmp_path / "x"),
                               "--topic", "/velocity=/cmd_vel")
    assert status == 2 and "/velocity is not one of /velDes, /velDesFil, /engine_data" in err
