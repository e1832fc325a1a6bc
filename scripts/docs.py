#!/usr/bin/env python3
"""The READMEs' generated tables, made anew from the code (node_kit.doc).

  scripts/docs.py [--check]     say which Markdown files differ from the code (exit 1)
  scripts/docs.py --write       rewrite their generated blocks

The files are README.md, launch/README.md, src/*/README.md and docs/*.md;
a block is ``<!-- params: MODULE:NAME -->`` ... ``<!-- /params -->`` (a
node's Param specs) or ``<!-- launch-args: launch/devkit.launch -->`` ...
``<!-- /launch-args -->``. Run it with the workspace sourced
(``source devel/setup.bash``): it imports the nodes' modules.
"""
from __future__ import annotations

import argparse
import difflib
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
# the packages' sources, after the sourced workspace's (whose relays also
# find the generated messages)
sys.path += [str(p) for p in sorted((ROOT / "src").glob("*/src"))]

from node_kit.doc import DocError, render  # noqa: E402


def markdown_files(root: pathlib.Path = ROOT) -> list[pathlib.Path]:
    """The Markdown files that may hold generated blocks."""
    files = [root / "README.md", root / "launch" / "README.md"]
    files += sorted(root.glob("src/*/README.md")) + sorted(root.glob("docs/*.md"))
    return [f for f in files if f.is_file()]


def main(argv: list[str] | None = None) -> int:
    """Check or rewrite the generated blocks; the exit status (0 up to date, 1 not)."""
    parser = argparse.ArgumentParser(prog="docs.py", description=__doc__.split("\n")[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="say which files differ (default)")
    mode.add_argument("--write", action="store_true", help="rewrite the generated blocks")
    args = parser.parse_args(argv)
    stale = []
    for path in markdown_files():
        text = path.read_text(encoding="utf-8")
        try:
            new = render(text, ROOT)
        except DocError as error:
            print(f"docs: {path.relative_to(ROOT)}: {error}", file=sys.stderr)
            return 1
        if new == text:
            continue
        name = str(path.relative_to(ROOT))
        if args.write:
            path.write_text(new, encoding="utf-8")
            print(f"docs: {name} rewritten")
        else:
            stale.append(name)
            sys.stdout.writelines(difflib.unified_diff(
                text.splitlines(True), new.splitlines(True), name, name + " (from the code)"))
    if stale:
        print(f"docs: {', '.join(stale)} differ from the code: run scripts/docs.py --write",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
