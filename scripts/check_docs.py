#!/usr/bin/env python3
"""Checks that the documents' links and named pages resolve, and that they
name no issue of the project's tracker.

The documents are README.md, every docs/*.md and the markdown cells of every
examples/*.ipynb. Three checks:

- links: every relative link, `[text](target)`, `![alt](target)`, a
  reference definition `[name]: target`, and HTML `href="..."` and
  `src="..."`, outside fenced code blocks and inline code. A target resolves
  relative to the file it is in (one starting with '/' relative to the
  repository's top folder), with the exact case of every name (the repository
  lives on a case-sensitive file system). Targets with a scheme (http:,
  https:, mailto:, ...) are not checked. A `#anchor` on a .md target, or
  alone (the same file), must be one of that file's headings under GitHub's
  rule: lowercase, every character but letters, digits, '_', '-' and space
  removed, each space a '-', and '-1', '-2', ... for repeated headings.
- named pages: every mention of a page as `docs/NAME.md`, in plain text,
  inline code and link text alike (but not in fenced code blocks), and in
  python/cpdip/*.py and *.pyi, must name a file that exists with that case,
  taken from the repository's top folder; a `#anchor` after it must be one
  of its headings.
- issue numbers: no reference to the tracker by number ("issue 26",
  "issues 15 and 27", "pull request 3", "(#12)") outside fenced code blocks.
  An outside project's ("upstream issue 12", "Debian bug #1034567",
  "owner/repo#12", a URL) is not the project's tracker and is allowed.

Each problem is printed as FILE:LINE: what is wrong (with what exists near
the target when that helps), and the exit status is 1; with none, one line
of summary and exit status 0. `--root DIR` checks another tree (default: the
repository this script is in). Python 3.11, the standard library alone.
"""

from __future__ import annotations

import argparse
import bisect
import difflib
import json
import os
import re
import sys
import urllib.parse
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath

# ---------------------------------------------------------------------------
# The markdown this checker understands


FENCE_OPEN = re.compile(r"^ {0,3}(`{3,}|~{3,})(.*)$")
ATX_HEADING = re.compile(r"^ {0,3}(#{1,6})(?:[ \t]+(.*?))?(?:[ \t]+#+)?[ \t]*$")
SETEXT_UNDERLINE = re.compile(r"^ {0,3}(=+|-+)[ \t]*$")
# [text](target "title") and ![alt](target); the text may hold one level of
# brackets (an image inside a link) and span lines
INLINE_LINK = re.compile(
    r"!?\[(?:[^\[\]\\]|\\.|\[(?:[^\[\]\\]|\\.)*\])*\]"
    r"\(\s*(<[^<>\n]*>|(?:[^\s()\\]|\\.|\((?:[^\s()\\]|\\.)*\))*)"
    r"(?:\s+(?:\"[^\"]*\"|'[^']*'|\([^()]*\)))?\s*\)"
)
REFERENCE_DEFINITION = re.compile(r"^ {0,3}\[[^\]]+\]:[ \t]*(<[^<>\n]*>|\S+)", re.MULTILINE)
HTML_ATTRIBUTE = re.compile(r"\b(?:href|src)\s*=\s*(\"([^\"]*)\"|'([^']*)')", re.IGNORECASE)
HTML_ANCHOR = re.compile(r"<a\s[^>]*\b(?:name|id)\s*=\s*[\"']([^\"']+)[\"']", re.IGNORECASE)
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
URL = re.compile(r"\b[A-Za-z][A-Za-z0-9+.-]*://[^\s<>()\"'`]+")
# a page named in text: docs/NAME.md, not part of a longer path
NAMED_PAGE = re.compile(r"(?<![\w./-])docs/((?:[\w.-]+/)*[\w.-]*\w\.md)(?![\w-])(#[\w-]+)?")
# the tracker by number; the lookbehind of the second keeps HTML entities,
# URL fragments and owner/repo#N out
ISSUE_WORDS = re.compile(
    r"\b(?:issues?|pull[ \t]+requests?|PRs?|tickets?)[ \t]*(?:\n[ \t]*)?(?:#|no\.?[ \t]*)?\d+\b",
    re.IGNORECASE,
)
ISSUE_HASH = re.compile(r"(?<![\w&/#])#\d+\b")
OUTSIDE_PROJECT = re.compile(
    r"(?:\bupstream|\bdebian|\bbug|\bbugs\.debian\.org|[\w.-]+/[\w.-]+)[ \t]*$", re.IGNORECASE
)


@dataclass
class Document:
    """One file's text as the checks see it."""

    path: Path  # the file on disk
    name: str  # relative to the root, with '/'
    text: str  # the markdown (a notebook's cells joined) or a Python file
    markdown: bool = True
    # for a notebook: the file's line of each line of `text`
    line_map: list[int] | None = None
    line_starts: list[int] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.line_starts = [0] + [m.end() for m in re.finditer("\n", self.text)]

    def line_of(self, offset: int) -> int:
        index = bisect.bisect_right(self.line_starts, offset) - 1
        if self.line_map is not None:
            return self.line_map[min(index, len(self.line_map) - 1)]
        return index + 1


def blank(text: str, start: int, end: int) -> str:
    """text with [start, end) replaced by spaces, its newlines kept."""
    return text[:start] + re.sub(r"[^\n]", " ", text[start:end]) + text[end:]


def without_fences(text: str) -> str:
    """The text with every fenced code block (fences included) blanked."""
    lines = text.split("\n")
    out = []
    fence = None  # (character, length) of the open fence
    for line in lines:
        if fence is None:
            m = FENCE_OPEN.match(line)
            if m and not (m.group(1)[0] == "`" and "`" in m.group(2)):
                fence = (m.group(1)[0], len(m.group(1)))
                out.append(" " * len(line))
                continue
            out.append(line)
        else:
            m = re.match(r"^ {0,3}(`{3,}|~{3,})[ \t]*$", line)
            if m and m.group(1)[0] == fence[0] and len(m.group(1)) >= fence[1]:
                fence = None
            out.append(" " * len(line))
    return "\n".join(out)


def without_code_spans(text: str) -> str:
    """The text with every inline code span blanked (a span ends at its
    paragraph: a blank line closes none)."""
    out = text
    i = 0
    n = len(text)
    while i < n:
        if text[i] == "\\" and i + 1 < n:
            i += 2
            continue
        if text[i] != "`":
            i += 1
            continue
        j = i
        while j < n and text[j] == "`":
            j += 1
        run = j - i
        k = j
        closed = False
        while k < n:
            if text.startswith("\n\n", k) or re.match(r"\n[ \t]*\n", text[k : k + 80]):
                break
            if text[k] == "`":
                m = k
                while m < n and text[m] == "`":
                    m += 1
                if m - k == run:
                    out = blank(out, i, m)
                    i = m
                    closed = True
                    break
                k = m
                continue
            k += 1
        if not closed:
            i = j
    return out


def github_anchor(heading: str) -> str:
    """GitHub's anchor of a heading's text."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link: its text
    text = re.sub(r"<[^>]+>", "", text)  # HTML tags
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors_of(doc_text: str) -> set[str]:
    """Every anchor a markdown text's headings (and its HTML anchors) give."""
    text = without_fences(doc_text)
    seen: dict[str, int] = {}
    anchors: set[str] = set()

    def add(heading: str) -> None:
        base = github_anchor(heading)
        count = seen.get(base, 0)
        seen[base] = count + 1
        anchors.add(base if count == 0 else f"{base}-{count}")

    lines = text.split("\n")
    for i, line in enumerate(lines):
        m = ATX_HEADING.match(line)
        if m:
            add(m.group(2) or "")
            continue
        if (
            i > 0
            and SETEXT_UNDERLINE.match(line)
            and lines[i - 1].strip()
            and not ATX_HEADING.match(lines[i - 1])
            and not re.match(r"^\s*([-*+]|\d+[.)]|\||>)", lines[i - 1])
            and "|" not in lines[i - 1]
        ):
            add(lines[i - 1])
    for m in HTML_ANCHOR.finditer(doc_text):
        anchors.add(m.group(1))
    return anchors


# ---------------------------------------------------------------------------
# Files: what is there, with its exact case


class Tree:
    def __init__(self, root: Path) -> None:
        self.root = root
        self._listings: dict[Path, list[str] | None] = {}
        self._anchors: dict[Path, set[str]] = {}

    def listing(self, folder: Path) -> list[str] | None:
        if folder not in self._listings:
            try:
                self._listings[folder] = sorted(os.listdir(folder))
            except OSError:
                self._listings[folder] = None
        return self._listings[folder]

    def rel(self, path: Path) -> str:
        try:
            return path.relative_to(self.root).as_posix() or "."
        except ValueError:
            return path.as_posix()

    def resolve(self, base: Path, target: str) -> tuple[Path | None, str]:
        """The file `target` names from folder `base` (exact case), or None
        and what is near it."""
        if target.startswith("/"):
            base, target = self.root, target.lstrip("/")
        parts = [p for p in PurePosixPath(target).parts if p not in ("", ".")]
        here = base
        for i, part in enumerate(parts):
            if part == "..":
                here = here.parent
                continue
            names = self.listing(here)
            if names is None:
                return None, f"{self.rel(here)} is not a folder"
            if part in names:
                here = here / part
                continue
            rest = "/".join(parts[i + 1 :])
            same = [n for n in names if n.lower() == part.lower()]
            if same:
                near = self.rel(here / same[0]) + (f"/{rest}" if rest else "")
                return None, f"{near} exists: the case differs"
            close = difflib.get_close_matches(part, names, n=3, cutoff=0.6)
            if close:
                return None, "near it: " + ", ".join(self.rel(here / c) for c in close)
            return None, f"no such name in {self.rel(here)}/"
        return here, ""

    def anchors(self, path: Path) -> set[str]:
        if path not in self._anchors:
            try:
                self._anchors[path] = anchors_of(path.read_text(encoding="utf-8"))
            except (OSError, UnicodeDecodeError):
                self._anchors[path] = set()
        return self._anchors[path]


def anchor_problem(anchors: set[str], anchor: str, page: str) -> str | None:
    if anchor in anchors:
        return None
    close = difflib.get_close_matches(anchor, sorted(anchors), n=3, cutoff=0.4)
    hint = ("; near it: " + ", ".join("#" + c for c in close)) if close else ""
    return f"no heading of {page} has the anchor #{anchor}{hint}"


# ---------------------------------------------------------------------------
# Reading the documents


def read_notebook(path: Path, name: str) -> Document:
    """A notebook's markdown cells, a blank line apart, each text line mapped
    to the notebook file's line that holds it."""
    raw_lines = path.read_text(encoding="utf-8").split("\n")
    notebook = json.loads("\n".join(raw_lines))
    texts: list[str] = []
    line_map: list[int] = []
    cursor = 0  # the raw line the search goes on from
    for cell in notebook.get("cells", []):
        source = cell.get("source", "")
        cell_text = "".join(source) if isinstance(source, list) else source
        markdown = cell.get("cell_type") == "markdown"
        if markdown and texts:
            line_map.append(cursor + 1)  # the blank line between two cells
        for piece in cell_text.split("\n"):
            found = find_raw_line(raw_lines, piece, cursor)
            if found is not None:
                cursor = found
            if markdown:
                line_map.append(cursor + 1)
        if markdown:
            texts.append(cell_text)
    return Document(path, name, "\n\n".join(texts), True, line_map or [1])


def find_raw_line(raw_lines: list[str], piece: str, start: int) -> int | None:
    """The notebook file's line, from `start` on, that holds the JSON string
    of one line of a cell (a whole string of the source list first)."""
    if not piece:
        return None
    for ascii_only in (False, True):
        encoded = json.dumps(piece, ensure_ascii=ascii_only)[1:-1]
        whole = (f'"{encoded}\\n",', f'"{encoded}\\n"', f'"{encoded}",', f'"{encoded}"')
        for i in range(start, len(raw_lines)):
            if raw_lines[i].strip() in whole:
                return i
    for ascii_only in (False, True):
        encoded = json.dumps(piece, ensure_ascii=ascii_only)[1:-1]
        for i in range(start, len(raw_lines)):
            if encoded in raw_lines[i]:
                return i
    return None


def documents(root: Path) -> tuple[list[Document], list[Document]]:
    """The markdown documents, and the Python files whose text names pages."""
    docs: list[Document] = []
    readme = root / "README.md"
    if readme.is_file():
        docs.append(Document(readme, "README.md", readme.read_text(encoding="utf-8")))
    for p in sorted((root / "docs").glob("*.md")):
        docs.append(Document(p, f"docs/{p.name}", p.read_text(encoding="utf-8")))
    for p in sorted((root / "examples").glob("*.ipynb")):
        docs.append(read_notebook(p, f"examples/{p.name}"))
    python: list[Document] = []
    for pattern in ("*.py", "*.pyi"):
        for p in sorted((root / "python" / "cpdip").glob(pattern)):
            python.append(
                Document(p, f"python/cpdip/{p.name}", p.read_text(encoding="utf-8"), False)
            )
    return docs, python


# ---------------------------------------------------------------------------
# The checks


@dataclass
class Report:
    problems: list[tuple[str, int, str]] = field(default_factory=list)
    files: int = 0
    links: int = 0
    named: int = 0

    def add(self, doc: Document, offset: int, what: str) -> None:
        item = (doc.name, doc.line_of(offset), what)
        if item not in self.problems:
            self.problems.append(item)


def check_target(tree: Tree, doc: Document, target: str, offset: int, report: Report) -> None:
    if target.startswith("<") and target.endswith(">"):
        target = target[1:-1]
    target = target.strip()
    if not target or SCHEME.match(target) or target.startswith("//"):
        return
    report.links += 1
    path_part, _, anchor = target.partition("#")
    path_part = urllib.parse.unquote(path_part.split("?", 1)[0])
    anchor = urllib.parse.unquote(anchor)
    if not path_part:
        if doc.markdown and anchor:
            problem = anchor_problem(anchors_of(doc.text), anchor, doc.name)
            if problem:
                report.add(doc, offset, f"link to #{anchor}: {problem}")
        return
    found, near = tree.resolve(doc.path.parent, path_part)
    if found is None:
        report.add(doc, offset, f"link to {target}: no such file ({near})")
        return
    if anchor and found.suffix == ".md" and found.is_file():
        problem = anchor_problem(tree.anchors(found), anchor, tree.rel(found))
        if problem:
            report.add(doc, offset, f"link to {target}: {problem}")


def check_links(tree: Tree, doc: Document, report: Report) -> list[tuple[int, int]]:
    """Checks the links; returns the spans of their targets."""
    text = without_code_spans(without_fences(doc.text))
    spans: list[tuple[int, int]] = []
    for m in INLINE_LINK.finditer(text):
        check_target(tree, doc, m.group(1), m.start(1), report)
        spans.append(m.span(1))
    for m in REFERENCE_DEFINITION.finditer(text):
        check_target(tree, doc, m.group(1), m.start(1), report)
        spans.append(m.span(1))
    for m in HTML_ATTRIBUTE.finditer(text):
        group = 2 if m.group(2) is not None else 3
        check_target(tree, doc, m.group(group), m.start(group), report)
        spans.append(m.span(group))
    return spans


def check_named_pages(
    tree: Tree, doc: Document, report: Report, link_spans: list[tuple[int, int]]
) -> None:
    text = without_fences(doc.text) if doc.markdown else doc.text
    for start, end in link_spans:  # a link's target is the link check's
        text = blank(text, start, end)
    for m in URL.finditer(text):  # a URL's path is another site's
        text = blank(text, m.start(), m.end())
    for m in NAMED_PAGE.finditer(text):
        report.named += 1
        page = "docs/" + m.group(1)
        found, near = tree.resolve(tree.root, page)
        if found is None or not found.is_file():
            why = near or "a folder, not a page"
            report.add(doc, m.start(), f"names the page {page}, which does not exist ({why})")
            continue
        if m.group(2):
            problem = anchor_problem(tree.anchors(found), m.group(2)[1:], page)
            if problem:
                report.add(doc, m.start(), f"names {page}{m.group(2)}: {problem}")


def check_issue_numbers(doc: Document, report: Report) -> None:
    text = without_fences(doc.text)
    for m in URL.finditer(text):
        text = blank(text, m.start(), m.end())
    hits = [(m.start(), m.group(0)) for m in ISSUE_WORDS.finditer(text)]
    hits += [(m.start(), m.group(0)) for m in ISSUE_HASH.finditer(text)]
    for start, words in sorted(hits):
        before = text[max(0, start - 40) : start]
        if OUTSIDE_PROJECT.search(before) or re.search(r"[\w.-]+/[\w.-]+$", before):
            continue
        words = " ".join(words.split())
        report.add(
            doc,
            start,
            f'names the issue tracker by number ("{words}"): say what the project does instead',
        )


def check(root: Path) -> Report:
    tree = Tree(root)
    docs, python = documents(root)
    report = Report()
    for doc in docs:
        spans = check_links(tree, doc, report)
        check_named_pages(tree, doc, report, spans)
        check_issue_numbers(doc, report)
    for doc in python:
        check_named_pages(tree, doc, report, [])
    report.files = len(docs) + len(python)
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Check the documents' links, named pages and the absence of issue numbers."
    )
    parser.add_argument(
        "--root",
        type=Path,
        default=Path(__file__).resolve().parent.parent,
        help="the tree to check (default: the repository of this script)",
    )
    args = parser.parse_args(argv)
    root = args.root.resolve()
    if not root.is_dir():
        print(f"check_docs: --root {args.root}: not a folder", file=sys.stderr)
        return 2
    report = check(root)
    for name, line, what in sorted(report.problems, key=lambda p: (p[0], p[1])):
        print(f"{name}:{line}: {what}")
    if report.problems:
        count = len(report.problems)
        print(f"docs: {count} problem{'s' if count != 1 else ''} ({report.files} files checked)")
        return 1
    print(
        f"docs: {report.files} files, {report.links} links, "
        f"{report.named} named pages: all resolve"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
