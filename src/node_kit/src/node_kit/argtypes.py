"""Command-line number types, one wording for every tool of the stack.

An argparse ``type=`` converts the text and checks it; its error becomes
argparse's one-line usage error, ``argument --NAME: <message>``:

* ``'abc' is not <allowed>``: the text is no number of the kind;
* ``<text> is invalid: it must be <allowed>``: a number outside the range.
"""
from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any


def number(check: Callable[[Any], bool], allowed: str, kind: type = float) -> Callable[[str], Any]:
    """An argparse type: `kind(text)` for which `check` holds.

    Args:
        check: the range, as a predicate on the converted value.
        allowed: the range in words, for the messages ("a finite number > 0").
        kind: float or int.
    """
    def convert(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {allowed}") from None
        if not check(value):
            raise argparse.ArgumentTypeError(f"{text} is invalid: it must be {allowed}")
        return value
    return convert


positive = number(lambda v: math.isfinite(v) and v > 0.0, "a finite number > 0")
seed = number(lambda s: s >= 0, "an integer >= 0", int)  # a random seed
