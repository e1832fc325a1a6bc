"""The console script of devkit_analysis's setup.py, through node_kit.entry.run
(a Ctrl-C before the analysis' imports ends it quietly)."""
from __future__ import annotations

from typing import NoReturn

from node_kit.entry import run


def analyze_bags() -> NoReturn:
    """``analyze_bags``: ``rosrun devkit_analysis analyze_bags``."""
    run("devkit_analysis.cli")
