"""node_kit.entry.run, the entry points' start, without ROS."""
from __future__ import annotations

import signal
import sys

import pytest

from node_kit.entry import run


@pytest.fixture
def module(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    before = {n: signal.getsignal(n) for n in (signal.SIGINT, signal.SIGTERM)}

    def write(name: str, body: str) -> str:
        (tmp_path / f"{name}.py").write_text(body)
        sys.modules.pop(name, None)
        return name
    yield write
    for number, handler in before.items():
        signal.signal(number, handler)


def test_the_status_of_main_is_the_exit_status(module):
    with pytest.raises(SystemExit) as done:
        run(module("entry_ok", "def main():\n    return 3\n"))
    assert done.value.code == 3


def test_a_ctrl_c_main_does_not_catch_is_130(module):
    with pytest.raises(SystemExit) as done:
        run(module("entry_int", "def main():\n    raise KeyboardInterrupt\n"))
    assert done.value.code == 130


def test_main_runs_with_pythons_own_handlers(module):
    name = module("entry_handlers", "import signal\nseen = {}\ndef main():\n"
                  "    seen['int'] = signal.getsignal(signal.SIGINT)\n"
                  "    seen['term'] = signal.getsignal(signal.SIGTERM)\n    return 0\n")
    with pytest.raises(SystemExit):
        run(name)
    seen = sys.modules[name].seen
    assert seen["int"] is signal.default_int_handler and seen["term"] is signal.SIG_DFL


def test_a_library_error_made_of_a_ctrl_c_is_130_too(module):
    # rospy.init_node turns a Ctrl-C into ROSInitException; it is a Ctrl-C all the same
    name = module("entry_wrapped", "def main():\n    try:\n        raise KeyboardInterrupt\n"
                  "    except KeyboardInterrupt:\n        raise RuntimeError('init failed')\n")
    with pytest.raises(SystemExit) as done:
        run(name)
    assert done.value.code == 130


def test_another_error_of_main_is_not_taken_for_a_ctrl_c(module):
    with pytest.raises(ValueError, match="bad"):
        run(module("entry_bad", "def main():\n    raise ValueError('bad')\n"))
