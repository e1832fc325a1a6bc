"""The console scripts of as_sim's setup.py: each starts its command through
node_kit.entry.run, which quiets a Ctrl-C from before the command's heavy
imports (this package's __init__ imports nothing, so nothing heavy comes first)."""
from __future__ import annotations

from typing import NoReturn

from node_kit.entry import run


def mil() -> NoReturn:
    """``as_sim_mil``: ``rosrun as_sim mil``."""
    run("as_sim.cli")


def fig12() -> NoReturn:
    """``as_sim_fig12``: ``rosrun as_sim fig12``."""
    run("as_sim.fig12")


def study() -> NoReturn:
    """``as_sim_study``: ``rosrun as_sim study``."""
    run("as_sim.study_cli")
