#!/usr/bin/env python3
"""The layout of the workspace as its code has it: each catkin package's
lines, its largest modules and functions, and the imports between packages.

  scripts/layout.py [--root DIR] [--top N] [--json]

Reads the Python modules under src/<package>/ (the package's module tree,
its node scripts and build scripts) and the C under src/<package>/ as text:
nothing is imported or run. tests/test_layers.py holds the import arrows
to the stack's layers.
"""
from __future__ import annotations

import argparse
import ast
import json
import sys
from collections import defaultdict
from pathlib import Path

C_SUFFIXES = (".c", ".h")


def packages(root: Path) -> list[str]:
    """The catkin packages under root/src (a folder with a package.xml)."""
    return sorted(p.parent.name for p in (root / "src").glob("*/package.xml"))


def python_files(root: Path, package: str) -> list[Path]:
    """The package's Python: its modules, node scripts (no suffix) and build scripts."""
    base = root / "src" / package
    files = [p for p in base.rglob("*.py") if "build" not in p.parts]
    files += [p for p in (base / "nodes").glob("*") if p.is_file() and p.suffix == ""]
    return sorted(files)


def imported_packages(path: Path, names: set[str]) -> set[str]:
    """The packages of `names` that the module at `path` imports (at any depth)."""
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    except SyntaxError:
        return set()
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
    return found & names


def arrows(root: Path) -> dict[str, dict[str, list[str]]]:
    """package -> imported package -> the files (relative to root) that import it."""
    names = set(packages(root))
    out: dict[str, dict[str, list[str]]] = {}
    for package in sorted(names):
        edges: dict[str, list[str]] = defaultdict(list)
        for path in python_files(root, package):
            for other in imported_packages(path, names) - {package}:
                edges[other].append(str(path.relative_to(root)))
        out[package] = {k: sorted(v) for k, v in sorted(edges.items())}
    return out


def functions(path: Path) -> list[tuple[int, str]]:
    """(lines, qualified name) of each function and method of a module."""
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    except SyntaxError:
        return []
    found = []

    def visit(node: ast.AST, prefix: str) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                found.append(((child.end_lineno or child.lineno) - child.lineno + 1, prefix + child.name))
                visit(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                visit(child, prefix + child.name + ".")
    visit(tree, "")
    return found


def count_lines(path: Path) -> int:
    """The lines of a text file."""
    return len(path.read_text(encoding="utf-8", errors="replace").splitlines())


def layout(root: Path, top: int) -> dict:
    """The figures of the layout (see the module's doc)."""
    rows, files, funcs = [], [], []
    for package in packages(root):
        py = python_files(root, package)
        c = sorted(p for p in (root / "src" / package).rglob("*") if p.suffix in C_SUFFIXES
                   and "build" not in p.parts)
        py_lines = sum(count_lines(p) for p in py)
        c_lines = sum(count_lines(p) for p in c)
        rows.append({"package": package, "python_lines": py_lines, "c_lines": c_lines,
                     "modules": len(py)})
        files += [(count_lines(p), str(p.relative_to(root))) for p in py + c]
        funcs += [(n, f"{p.relative_to(root)}:{name}") for p in py for n, name in functions(p)]
    return {"packages": rows,
            "largest_files": [{"lines": n, "file": f} for n, f in sorted(files, reverse=True)[:top]],
            "largest_functions": [{"lines": n, "function": f}
                                  for n, f in sorted(funcs, reverse=True)[:top]],
            "imports": {p: {k: len(v) for k, v in e.items()} for p, e in arrows(root).items()}}


def main(argv: list[str] | None = None) -> int:
    """Print the layout; returns the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", default=str(Path(__file__).resolve().parents[1]))
    parser.add_argument("--top", type=int, default=10, help="largest files and functions shown")
    parser.add_argument("--json", action="store_true", help="the figures as JSON")
    args = parser.parse_args(argv)
    figures = layout(Path(args.root), args.top)
    if args.json:
        json.dump(figures, sys.stdout, indent=1)
        print()
        return 0
    print("| package | Python lines | C lines | files |\n|---|---|---|---|")
    for r in figures["packages"]:
        print(f"| {r['package']} | {r['python_lines']} | {r['c_lines']} | {r['modules']} |")
    print("\nlargest files:")
    for r in figures["largest_files"]:
        print(f"  {r['lines']:5d}  {r['file']}")
    print("\nlargest functions:")
    for r in figures["largest_functions"]:
        print(f"  {r['lines']:5d}  {r['function']}")
    print("\nimports between packages (files importing):")
    for package, edges in figures["imports"].items():
        shown = ", ".join(f"{k} ({n})" for k, n in edges.items()) or "nothing of the stack"
        print(f"  {package} -> {shown}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
