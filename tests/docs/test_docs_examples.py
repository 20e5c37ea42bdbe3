"""Every example in the docs runs: README.md and each page under docs/, top to bottom, in a
folder of its own.

- ```toml blocks are built by the scene loader (glsph.sim.scenes.scene_from_toml); one whose
  first line is `# file: NAME.toml` is also written to NAME.toml for the page's later examples;
- ```python blocks run in one namespace per page, in order;
- command lines, in ```sh blocks and in indented code blocks: `glsph ...` and
  `python3 -m glsph ...` are parsed by the argument parser, their SCENE must be a built-in scene or
  a file an earlier example wrote, and the cheap ones run (`glsph scenes`, `glsph info`, and
  `glsph render` with at most 3 frames of at most 2 steps); `python3 scripts/NAME.py` and
  `python3 -m pytest PATH` must name files that exist.

The examples are kept small (a few steps, small grids) so that the pages run in about a minute on
llvmpipe. Mutations caught: a misspelt flag, a TOML key the loader does not know, a Python example
that raises, a page that names a script that is not there."""
import contextlib
import io
import shlex
from pathlib import Path

import pytest
from docs_markdown import ROOT, blocks, pages

from glsph.cli import build_parser, main
from glsph.sim.builtin import SCENES
from glsph.sim.scenes import scene_from_toml

RUN_FRAMES, RUN_STEPS = 3, 2     # a render at most this long runs; longer ones are parsed only


def examples(page):
    return [b for b in blocks(page.read_text())
            if (b.kind == "fence" and b.info in ("python", "toml", "sh")) or b.kind == "code"]


PAGES = [p for p in pages() if examples(p)]


def command_lines(text: str):
    for line in text.splitlines():
        line = line.split(" #", 1)[0].strip()
        if line:
            yield line


def glsph_arguments(words):
    """The argument list of a glsph command line, or None for any other line."""
    if words[:1] == ["glsph"]:
        return words[1:]
    if words[:3] == ["python3", "-m", "glsph"]:
        return words[3:]
    return None


def check_command(line: str, where: str):
    if line.split()[0] not in ("glsph", "python3"):
        return          # not a command: a formula, a listing, an error message
    parts = [shlex.split(p, comments=True) for p in line.split("&&")]
    for words in parts:
        if words[:2] == ["python3", "-m"] and words[2:3] == ["pytest"]:
            valued = {"-m", "-k", "-p"}          # options whose next word is their value, not a path
            for before, path in zip(words[2:], words[3:]):
                if not path.startswith("-") and before not in valued:
                    assert (ROOT / path.split("::")[0]).exists(), f"{where}: {path} does not exist"
        elif words[:1] == ["python3"] and len(words) > 1 and words[1].startswith("scripts/"):
            assert (ROOT / words[1]).is_file(), f"{where}: {words[1]} does not exist"
        args = glsph_arguments(words)
        if args is None:
            continue
        try:
            parsed = build_parser().parse_args(args)
        except SystemExit:
            pytest.fail(f"{where}: `{line}` is not a valid glsph command line")
        scene = getattr(parsed, "scene", None)
        if scene is not None and scene not in SCENES:
            assert Path(scene).is_file(), \
                f"{where}: `{line}` names {scene}, neither a built-in scene nor a file an example wrote"
        verb = args[0]
        cheap = verb in ("scenes", "info") or (
            verb == "render" and not parsed.resume and (parsed.frames or 80) <= RUN_FRAMES
            and (parsed.steps_per_frame or 99) <= RUN_STEPS)
        if cheap:
            out, err = io.StringIO(), io.StringIO()
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                status = main(args)
            assert status == 0, f"{where}: `{line}` exited {status}:\n{err.getvalue()}"


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_the_examples_of_a_page_run(page, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__docs__"}
    name = page.relative_to(ROOT)
    for block in examples(page):
        where = f"{name}:{block.line}"
        text = block.text
        if block.kind == "fence" and block.info == "toml":
            scene = scene_from_toml(text)
            assert len(scene.position) > 0, where
            first = text.splitlines()[0]
            if first.startswith("# file:"):
                (tmp_path / first.removeprefix("# file:").strip()).write_text(text)
        elif block.kind == "fence" and block.info == "python":
            with contextlib.redirect_stdout(io.StringIO()):
                exec(compile(text, where, "exec"), namespace)    # noqa: S102 (the docs' own examples)
        else:
            for line in command_lines(text):
                check_command(line, where)
