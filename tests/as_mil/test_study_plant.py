"""The tuning study on another plant (`study --plant-params YAML`, a calibrated
vehicle's plant.yaml): every run is on it, and a folder keeps the study of
one plant."""
from __future__ import annotations

import csv
import json
import os

from as_mil.case import Case, run_case
from as_mil.study_cli import main

PLANT = {"mu_bore": 0.78, "K_p": 18.75}
ONE = ["--mass", "250", "--seed", "1", "--workers", "1"]


def measures(out) -> dict[str, dict]:
    with open(os.path.join(out, "study.csv"), newline="") as f:
        return {r["filter"]: json.loads(r["measures_json"]) for r in csv.DictReader(f)}


def test_every_run_of_the_study_is_on_the_plant_of_its_yaml(tmp_path):
    yaml_path = tmp_path / "plant.yaml"
    yaml_path.write_text("".join(f"{k}: {v}\n" for k, v in PLANT.items()))
    out = tmp_path / "study"
    assert main(["--out", str(out), "--plant-params", str(yaml_path), *ONE]) == 0
    got = measures(out)
    for name, filt in (("off", "off"), ("feedback", "feedback")):
        want = run_case(Case("S_FIELD", 250.0, 1, filt, plant=PLANT))
        default = run_case(Case("S_FIELD", 250.0, 1, filt))
        assert got[name]["segments"] == json.loads(json.dumps(want["segments"]))
        assert got[name]["segments"] != json.loads(json.dumps(default["segments"]))
    assert json.loads((out / "plant.json").read_text()) == PLANT


def test_a_folder_of_one_plants_study_refuses_another_plant(tmp_path, capsys):
    yaml_path = tmp_path / "plant.yaml"
    yaml_path.write_text("mu_bore: 0.78\n")
    out = tmp_path / "study"
    assert main(["--out", str(out), *ONE]) == 0
    assert main(["--out", str(out), "--plant-params", str(yaml_path), *ONE]) == 1
    assert "holds a study of another plant (the default plant)" in capsys.readouterr().err


def test_a_plant_yaml_with_an_unknown_parameter_is_a_usage_error(tmp_path, capsys):
    yaml_path = tmp_path / "plant.yaml"
    yaml_path.write_text("mu_bor: 0.78\n")
    assert main(["--out", str(tmp_path / "s"), "--plant-params", str(yaml_path), *ONE]) == 2
    err = capsys.readouterr().err
    assert "--plant-params" in err and "mu_bor" in err and "did you mean mu_bore" in err
