"""The console scripts of as_mil's setup.py: each starts its command through
node_kit.entry.run, which quiets a Ctrl-C from before the command's heavy
imports (this package's __init__ imports nothing, so nothing heavy comes first)."""
from __future__ import annotations

from typing import NoReturn

from node_kit.entry import run


def mil() -> NoReturn:
    """``devkit_mil``: ``rosrun as_mil mil``."""
    run("as_mil.mil_cli")


def fig12() -> NoReturn:
    """``devkit_fig12``: ``rosrun as_mil fig12``."""
    run("as_mil.fig12")


def study() -> NoReturn:
    """``devkit_study``: ``rosrun as_mil study``."""
    run("as_mil.study_cli")


def calibrate() -> NoReturn:
    """``devkit_calibrate``: ``rosrun as_mil calibrate``."""
    run("as_mil.calibrate_cli")
