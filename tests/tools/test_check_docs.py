#!/usr/bin/env python3
"""The test of scripts/check_docs.py (CTest: docs.links).

It builds a made-up tree in a temporary folder, a README, a docs page, a
notebook and a Python file with known faults, and checks that the checker
reports exactly those, each at its line; then the same tree with the faults
mended, which must pass; then the repository itself, which must pass too.
Run as `python3 tests/tools/test_check_docs.py` (the standard library alone).
"""

import json
import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CHECKER = REPO / "scripts" / "check_docs.py"
FENCE = "```"

README = f"""# Demo

A [good link](docs/Guide.md) and a [broken link](docs/missing.md).

Read docs/guide.md before the rest.

The [setup](docs/Guide.md#set-up) section, and [a page in the wrong case](docs/guide.md).

This was fixed in issue 26.

{FENCE}sh
see [old](docs/gone.md) and issue 3, docs/gone.md, <img src="gone.png">
{FENCE}

A [good anchor](docs/Guide.md#setting-up-the-rig), [this page's](#a-second-heading) and
[an image](docs/img/plot.png); `[inline code](nothere.md)` is no link.
Debian bug #1034567 and <https://github.com/x/y/issues/12> are another project's.

## A second heading
"""

GUIDE = """# Guide

## Setting up the rig

Back to the [README](../README.md#demo); <img src="img/plot.png" alt="a plot">
and <img src="img/missing.png">.

This is (#12) again, and the same issue
holds for issues 15 and 27.
"""

NOTEBOOK_CELLS = [
    ("markdown", "# Tour\n\nConventions (docs/GUIDE.md): the state first.\n"),
    ("code", "print('docs/none.md: a code cell, not checked')\n"),
    ("markdown", "## More\n\nThe [guide](../docs/Guide.md#setting-up-the-rig); see issue 7.\n"),
]

PYTHON = '''"""The package (docs/guide.md#setting-up-the-rig)."""\n\nX = 1  # see docs/Guide.md\n'''


def write_notebook(path: Path, cells: list[tuple[str, str]]) -> None:
    notebook = {
        "cells": [
            {
                "cell_type": kind,
                "metadata": {},
                "source": text.splitlines(keepends=True),
                **({"execution_count": None, "outputs": []} if kind == "code" else {}),
            }
            for kind, text in cells
        ],
        "metadata": {},
        "nbformat": 4,
        "nbformat_minor": 5,
    }
    path.write_text(json.dumps(notebook, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")


def make_tree(root: Path, readme: str, guide: str, cells, python: str) -> None:
    (root / "docs" / "img").mkdir(parents=True)
    (root / "examples").mkdir()
    (root / "python" / "cpdip").mkdir(parents=True)
    (root / "README.md").write_text(readme, encoding="utf-8")
    (root / "docs" / "Guide.md").write_text(guide, encoding="utf-8")
    (root / "docs" / "img" / "plot.png").write_bytes(b"\x89PNG\r\n")
    write_notebook(root / "examples" / "tour.ipynb", cells)
    (root / "python" / "cpdip" / "__init__.py").write_text(python, encoding="utf-8")


def line_of(path: Path, needle: str) -> int:
    for number, line in enumerate(path.read_text(encoding="utf-8").split("\n"), 1):
        if needle in line:
            return number
    raise AssertionError(f"{needle!r} not in {path}")


def run_checker(*args: str) -> tuple[int, list[str]]:
    done = subprocess.run(
        [sys.executable, str(CHECKER), *args], capture_output=True, text=True, timeout=120
    )
    return done.returncode, done.stdout.splitlines() + done.stderr.splitlines()


PROBLEM = re.compile(r"^(?P<file>[^:]+):(?P<line>\d+): (?P<what>.+)$")


class CheckDocs(unittest.TestCase):
    def test_finds_exactly_the_faults(self) -> None:
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            make_tree(root, README, GUIDE, NOTEBOOK_CELLS, PYTHON)
            code, lines = run_checker("--root", str(root))
            self.assertEqual(code, 1, "\n".join(lines))
            problems = [PROBLEM.match(x).groupdict() for x in lines if PROBLEM.match(x)]
            found = sorted((p["file"], int(p["line"])) for p in problems)
            notebook = root / "examples" / "tour.ipynb"
            # (file, line, what the message must say)
            expected = [
                ("README.md", 3, "link to docs/missing.md: no such file"),
                ("README.md", 5, "names the page docs/guide.md, which does not exist"),
                ("README.md", 7, "no heading of docs/Guide.md has the anchor #set-up"),
                ("README.md", 7, "link to docs/guide.md: no such file (docs/Guide.md exists"),
                ("README.md", 9, '("issue 26")'),
                ("docs/Guide.md", 6, "link to img/missing.png: no such file"),
                ("docs/Guide.md", 8, '("#12")'),
                ("docs/Guide.md", 9, '("issues 15")'),
                (
                    "examples/tour.ipynb",
                    line_of(notebook, "Conventions (docs/GUIDE.md)"),
                    "names the page docs/GUIDE.md, which does not exist (docs/Guide.md exists",
                ),
                ("examples/tour.ipynb", line_of(notebook, "see issue 7"), '("issue 7")'),
                (
                    "python/cpdip/__init__.py",
                    1,
                    "names the page docs/guide.md, which does not exist (docs/Guide.md exists",
                ),
            ]
            said = "the checker said:\n" + "\n".join(lines)
            self.assertEqual(found, sorted((f, n) for f, n, _ in expected), said)
            for file, line, what in expected:
                messages = [
                    p["what"] for p in problems if (p["file"], int(p["line"])) == (file, line)
                ]
                self.assertTrue(
                    any(what in m for m in messages),
                    f"{file}:{line}: wanted {what!r}, got {messages}",
                )
            self.assertEqual(lines[-1], "docs: 11 problems (4 files checked)")

    def test_a_clean_tree_passes(self) -> None:
        readme = (
            README.replace("(docs/missing.md)", "(docs/img/plot.png)")
            .replace("Read docs/guide.md", "Read docs/Guide.md")
            .replace("#set-up", "#setting-up-the-rig")
            .replace("(docs/guide.md)", "(docs/Guide.md)")
            .replace("in issue 26", "in the guide")
        )
        guide = (
            GUIDE.replace("img/missing.png", "img/plot.png")
            .replace("(#12)", "so")
            .replace("issues 15 and 27", "both")
        )
        cells = [
            (kind, text.replace("docs/GUIDE.md", "docs/Guide.md").replace("; see issue 7", ""))
            for kind, text in NOTEBOOK_CELLS
        ]
        python = PYTHON.replace("docs/guide.md", "docs/Guide.md")
        with tempfile.TemporaryDirectory() as tmp:
            root = Path(tmp)
            make_tree(root, readme, guide, cells, python)
            code, lines = run_checker("--root", str(root))
            self.assertEqual(code, 0, "\n".join(lines))
            self.assertEqual(len(lines), 1, lines)
            m = re.fullmatch(
                r"docs: (\d+) files, (\d+) links, (\d+) named pages: all resolve", lines[0]
            )
            self.assertIsNotNone(m, lines[0])
            # README, Guide.md, the notebook and __init__.py; the links outside
            # code: README 7 (one an anchor alone), Guide 3, the notebook 1;
            # the pages named outside links: README 1, the notebook 1, Python 2
            self.assertEqual(m.groups(), ("4", "11", "4"), lines[0])

    def test_the_repository_passes(self) -> None:
        code, lines = run_checker()
        self.assertEqual(code, 0, "\n".join(lines))
        self.assertRegex(lines[-1], r"^docs: \d+ files, \d+ links, \d+ named pages: all resolve$")


if __name__ == "__main__":
    unittest.main(verbosity=2)
