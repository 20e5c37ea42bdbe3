"""The README is a front page that agrees with what a fresh clone does, and every link in the
docs leads somewhere: at most 200 lines; its two set-up commands are the main job and the test
command, the latter run verbatim by .ci/run; every relative link in README.md, CONVENTIONS.md and
docs/ names a file that exists and, with #anchor, a heading of that page. Mutations caught: a
set-up command edited in one place only, a page renamed, a heading reworded under its links."""
import re

from docs_markdown import ROOT, blocks, pages

MAIN_JOB = "python3 -m pip install . && python3 -m glsph render cup --out frames"
TESTS = "python3 -m pip install '.[test]' && python3 -m pytest"
# pages linked before they are in this tree: checked like any other once they exist
NOT_YET_HERE = {"docs/outputs.md"}
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def code_lines(text):
    return {line.strip() for b in blocks(text) if b.kind in ("code", "fence") for line in b.text.splitlines()}


def test_readme_is_a_front_page_with_the_two_commands():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 200, "README.md is over 200 lines: move sections into docs/"
    lines = code_lines(readme)
    assert MAIN_JOB in lines and TESTS in lines, "README.md's set-up commands changed"
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines()]
    assert any(line.startswith(TESTS) for line in ci), ".ci/run does not run README.md's test command verbatim"


def slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.lstrip("#").strip().lower().replace("`", "")
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(page) -> set:
    return {slug(b.lines[0]) for b in blocks(page.read_text()) if b.kind == "heading"}


def test_every_relative_link_resolves():
    broken = []
    for page in pages():
        for block in blocks(page.read_text()):
            if block.kind not in ("prose", "table", "heading"):
                continue
            for target in LINK.findall("\n".join(block.lines)):
                if re.match(r"[a-z]+:", target):
                    continue            # a web address
                path, _, anchor = target.partition("#")
                file = (page.parent / path).resolve() if path else page
                name = f"{page.relative_to(ROOT)}:{block.line}: {target}"
                if not file.exists():
                    if str(file.relative_to(ROOT)) not in NOT_YET_HERE:
                        broken.append(f"{name} (no such file)")
                elif anchor and file.suffix == ".md" and anchor not in anchors(file):
                    broken.append(f"{name} (no such heading)")
    assert not broken, "broken links:\n" + "\n".join(broken)
