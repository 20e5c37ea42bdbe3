"""Generated pages are wrapped as the hand-written ones are (glsph.tools.markdown.wrap): prose and
list items refilled at 100 characters, tables, headings, code and images left as they are, no
word lost or split. docs/compare.md's generator goes through it. Mutation caught: a generator that
skips wrap (its intro paragraph is one line of 330 characters); wrap dropping a list's
continuation indent, or re-wrapping a table or a code block."""
from glsph.tools import compare_report
from glsph.tools.markdown import WIDTH, wrap

LONG = "a fairly long sentence of words that goes on " * 6


def test_prose_and_items_are_refilled_and_nothing_else_changes():
    table, code, image = f"| {LONG} |\n|---|", f"    {LONG}", f"![{LONG}](images/x.png)"
    fence = f"```\n{LONG}\n```"
    text = f"# {LONG}\n\n{LONG}\n\n{table}\n\n{code}\n\n- {LONG}\n  {LONG}\n- short\n\n{fence}\n\n{image}\n"
    out = wrap(text)
    for kept in (table, code, fence, image, f"# {LONG}"):
        assert kept in out, kept[:40]
    prose = out.split(f"{table}")[0].split("\n")[2:] + out.split(code)[1].split(fence)[0].split("\n")
    assert all(len(line) <= WIDTH for line in prose), [len(line) for line in prose]
    assert out.count("\n- ") == 2 and all(line.startswith(("- ", "  ")) for line in
                                          out.split(code)[1].split(fence)[0].strip().split("\n"))
    assert out.split() == text.split()          # the same words, in the same order


def test_the_compare_page_comes_out_wrapped():
    numbers = {"steps": 10, "grid": "32^3", "seconds": 1.0, "gpu_ms_per_step": 5.0, "direct_ms_per_step": 50.0,
               "fill_height_difference": 0.01}
    page = compare_report.markdown({"cup": numbers}, "python3 scripts/compare.py", "a note", "images/compare")
    prose = [line for line in page.split("\n") if line and not line.startswith(("|", "#", "!["))]
    assert prose and max(len(line) for line in prose) <= WIDTH
