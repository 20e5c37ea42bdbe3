"""The Markdown pages the docs tests read, cut into blocks: fenced code, indented code, tables,
headings and prose (what the line-length rule and the example runner need, no more)."""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
LIST_ITEM = re.compile(r"^\s*([-*+]|\d+\.)\s+")


def pages() -> list[Path]:
    """README.md, CONVENTIONS.md and every page under docs/."""
    return [ROOT / "README.md", ROOT / "CONVENTIONS.md", *sorted((ROOT / "docs").rglob("*.md"))]


@dataclass
class Block:
    kind: str        # "fence", "code", "table", "heading", "prose"
    line: int        # 1-based line of its first line in the page
    lines: list
    info: str = ""   # a fence's info string: "python", "toml", "sh", ...

    @property
    def text(self) -> str:
        """A fence's body, or an indented block's lines with their common indent removed."""
        body = self.lines[1:-1] if self.kind == "fence" else self.lines
        indent = min((len(s) - len(s.lstrip()) for s in body if s.strip()), default=0)
        return "\n".join(s[indent:] for s in body) + "\n"


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def blocks(text: str) -> list[Block]:
    """The page's blocks in order. A fence runs from ``` to ```; an indented code block starts
    after a blank line with 4 or more spaces and no list marker; a table is lines starting with
    |; everything else between blank lines (or list items) is prose."""
    lines = text.split("\n")
    out, i, after_blank = [], 0, True
    while i < len(lines):
        line = lines[i]
        if line.lstrip().startswith("```"):
            j = i + 1
            while j < len(lines) and not lines[j].lstrip().startswith("```"):
                j += 1
            out.append(Block("fence", i + 1, lines[i:j + 1], line.strip().strip("`").strip()))
            i, after_blank = j + 1, False
        elif not line.strip():
            i, after_blank = i + 1, True
        elif line.lstrip().startswith("|"):
            j = i
            while j < len(lines) and lines[j].lstrip().startswith("|"):
                j += 1
            out.append(Block("table", i + 1, lines[i:j]))
            i, after_blank = j, False
        elif line.startswith("#"):
            out.append(Block("heading", i + 1, [line]))
            i, after_blank = i + 1, False
        elif after_blank and _indent(line) >= 4 and not LIST_ITEM.match(line):
            j = i
            while j < len(lines) and (_indent(lines[j]) >= 4 or
                                      (not lines[j].strip() and j + 1 < len(lines) and _indent(lines[j + 1]) >= 4
                                       and lines[j + 1].strip())):
                j += 1
            out.append(Block("code", i + 1, lines[i:j]))
            i, after_blank = j, False
        else:
            j = i + 1
            while j < len(lines) and lines[j].strip() and not lines[j].lstrip().startswith(("```", "|")) \
                    and not lines[j].startswith("#") and not LIST_ITEM.match(lines[j]):
                j += 1
            out.append(Block("prose", i + 1, lines[i:j]))
            i, after_blank = j, False
    return out
