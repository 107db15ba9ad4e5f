"""Print the shape of the code: lines per module, the functions over 60 lines, duplicated blocks.

    python scripts/house_metrics.py [--rev REV]   # REV: measure a git revision instead of the tree

Duplicated blocks come from pylint's similarity checker (``pip install pylint``), six or more
lines alike, imports and docstrings ignored; without pylint that part is left out and says so.
"""

from __future__ import annotations

import argparse
import ast
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LONG = 60


def _tree(rev: str | None) -> Path:
    if rev is None:
        return ROOT
    out = Path(tempfile.mkdtemp(prefix="house-"))
    subprocess.run(f"git -C {ROOT} archive {rev} backend | tar -x -C {out}", shell=True, check=True)
    return out


def _code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function without its docstring."""
    length = node.end_lineno - node.lineno + 1
    first = node.body[0]
    if (
        isinstance(first, ast.Expr)
        and isinstance(first.value, ast.Constant)
        and isinstance(first.value.value, str)
    ):
        length -= first.end_lineno - first.lineno + 1
    return length


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rev", help="a git revision to measure (default: the working tree)")
    args = ap.parse_args()
    root = _tree(args.rev)
    files = sorted((root / "backend" / "railcomfort").rglob("*.py"))
    files = [f for f in files if "migrations" not in f.parts]
    total = 0
    print("lines  module")
    rooms: dict[str, int] = {}
    long_functions = []
    for f in files:
        text = f.read_text()
        n = text.count("\n")
        total += n
        rel = f.relative_to(root / "backend")
        room = rel.parts[1] if len(rel.parts) > 2 else rel.stem
        rooms[room] = rooms.get(room, 0) + n
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > LONG:
                    long_functions.append((length, _code_lines(node), f"{rel}:{node.name}"))
    for room, n in sorted(rooms.items(), key=lambda kv: -kv[1]):
        print(f"{n:6d}  {room}")
    print(f"{total:6d}  total in {len(files)} files")
    code_long = sum(1 for _, code, _ in long_functions if code > LONG)
    print(
        f"\nfunctions over {LONG} lines: {len(long_functions)} ({code_long} of them over {LONG} without the docstring)"
    )
    print(" lines   code  function")
    for length, code, name in sorted(long_functions, reverse=True):
        print(f"{length:6d} {code:6d}  {name}")
    symilar = shutil.which("symilar") or str(Path(sys.executable).parent / "symilar")
    if Path(symilar).exists():
        p = subprocess.run(
            [
                symilar,
                "-d",
                "6",
                "--ignore-imports",
                "--ignore-docstrings",
                "--ignore-comments",
                *map(str, files),
            ],
            capture_output=True,
            text=True,
        )
        blocks = p.stdout.count("similar lines in")
        print(f"\nduplicated blocks (6+ lines alike): {blocks}")
        print(p.stdout.strip().splitlines()[-1] if p.stdout.strip() else "")
    else:
        print("\nduplicated blocks: pylint's symilar is not installed (pip install pylint)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
