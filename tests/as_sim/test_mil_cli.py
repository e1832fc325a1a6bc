"""The offline MiL runner as a user calls it."""
import csv
import json
import subprocess

from as_sim.cli import main
from as_sim.mil import CSV_COLUMNS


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
    summary = json.loads(open(f"{out}.json").read())
    assert summary["turned"] is True and summary["mass_kg"] == 150
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_cli_names_a_bad_parameter(capsys):
    assert main(["--set", "mass_kg=3"]) == 2
    assert "unknown plant parameter 'mass_kg'" in capsys.readouterr().err
    assert main(["--scenario", "S_NONE"]) == 2


def test_rosrun_mil_lists_the_parameters():
    out = subprocess.run(["rosrun", "as_sim", "mil", "--help"], capture_output=True, text=True,
                         check=True).stdout
    assert "k_stic" in out and "sigma_rel" in out and "--filter" in out


def test_the_console_script_is_on_path():
    out = subprocess.run(["as_sim_mil", "--scenario", "S_BF", "--mass", "200", "--filter",
                          "reference"], capture_output=True, text=True, check=True).stdout
    assert out.startswith("S_BF 200 kg filter=reference seed=1: no turn commanded")
