"""The console script of as_mil's setup.py, through node_kit.entry.run
(a Ctrl-C before the calibration's imports ends it quietly)."""
from __future__ import annotations

from typing import NoReturn

from node_kit.entry import run


def calibrate() -> NoReturn:
    """``as_mil_calibrate``: ``rosrun as_mil calibrate``."""
    run("as_mil.calibrate_cli")
