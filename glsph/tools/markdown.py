"""Prose of a generated Markdown page wrapped at the docs' width (100 characters), as the
hand-written pages are: a paragraph or list item is refilled, its continuation lines under
the item's text; tables, headings, fenced and indented code and lone images stay as given."""
from __future__ import annotations

import re
import textwrap

WIDTH = 100
LIST_ITEM = re.compile(r"^(\s*)([-*+]|\d+\.)\s+")


def _flush(out: list, paragraph: list, width: int):
    if not paragraph:
        return
    first = paragraph[0]
    item = LIST_ITEM.match(first)
    lead = item.group(0) if item else " " * (len(first) - len(first.lstrip()))
    hang = " " * len(lead)
    words = " ".join(line.strip() for line in paragraph)
    if item:
        words = words[len(lead.strip()):].strip()      # the marker is in the lead
    out.extend(textwrap.wrap(words, width, initial_indent=lead, subsequent_indent=hang,
                             break_long_words=False, break_on_hyphens=False) or [first])
    paragraph.clear()


def wrap(text: str, width: int = WIDTH) -> str:
    """The page with its prose refilled to `width` (words are never split)."""
    out, paragraph, fenced, after_blank = [], [], False, True
    for line in text.split("\n"):
        bare = line.strip()
        if bare.startswith("```"):
            _flush(out, paragraph, width)
            fenced = not fenced
            out.append(line)
        elif fenced or bare.startswith("|") or line.startswith("#") or not bare \
                or (after_blank and not paragraph and len(line) - len(line.lstrip()) >= 4 and not LIST_ITEM.match(line)) \
                or (bare.startswith("![") and bare.endswith(")")):
            _flush(out, paragraph, width)
            out.append(line)
        else:
            if LIST_ITEM.match(line):
                _flush(out, paragraph, width)
            paragraph.append(line)
        after_blank = not bare
    _flush(out, paragraph, width)
    return "\n".join(out)
