"""Markdown prose is wrapped at 100 characters: README.md, CONVENTIONS.md and every page under
docs/. Tables and code (fenced or indented) are exempt, and so are a line of one word and a line
that is one image (neither can be broken). Mutation caught: joining two lines of a paragraph fails it."""
from docs_markdown import ROOT, blocks, pages

WIDTH = 100


def long_lines(text: str) -> list[tuple[int, int]]:
    """(line number, length) of every prose or heading line over WIDTH characters."""
    found = []
    for block in blocks(text):
        if block.kind not in ("prose", "heading"):
            continue
        for k, line in enumerate(block.lines):
            bare = line.strip()
            image = bare.startswith("![") and bare.endswith(")") and bare.count("](") == 1
            if len(line) > WIDTH and " " in bare and not image:
                found.append((block.line + k, len(line)))
    return found


def test_the_rule_sees_prose_and_not_tables_or_code():
    prose = "word " * 30
    image = f"![{prose}](images/a.png)"
    text = (f"# Title\n\n{prose}\n\n| {prose} |\n|---|\n\n    {prose}\n\n```\n{prose}\n```\n\n- {prose}\n"
            f"\n{image}\n\nan image inline {image}\n")
    assert long_lines(text) == [(3, len(prose)), (14, len(prose) + 2), (18, len(image) + 16)]


def test_every_page_is_wrapped_at_100_characters():
    too_long = [f"{page.relative_to(ROOT)}:{line}: {length} characters"
                for page in pages() for line, length in long_lines(page.read_text())]
    assert not too_long, "prose lines over 100 characters (wrap them):\n" + "\n".join(too_long)
