"""GLSL loading: files from glsl/, #include, injected #defines, #line mapping.

Each shader stage is a file in glsl/ whose first line is `#version`. The
loader expands `#include "name.glsl"` recursively (with a depth guard), puts
the caller's `#define`s right after `#version`, and emits `#line L S`
directives, S being an index into the list of files that went into the text.
Mesa prints every location as source 0 whatever #line said, so the file index
is also carried in the line number itself: L = index * LINE_BASE + line.
A compile or link error is re-raised as ShaderError naming the .glsl file and
line, with the driver's message and the offending lines.

Every file declares the macros it reads in a comment line

    // Macros: NAME, OTHER_NAME (a note in lower case)

(a macro not defined is off, unless the file says otherwise). A define the
caller asks for that no file of the program declares is refused: it would be
a typo or a switch nobody reads any more. Defines offered to every program
(`optional`, such as the scene's feature flags) are injected only where a
file declares them.
"""
from __future__ import annotations

import re
from pathlib import Path

from ..model.errors import ShaderError

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"\s*$')
_MACROS = re.compile(r"^\s*//\s*Macros:\s*(.*)$")
_NAME = re.compile(r"\b[A-Z][A-Z0-9_]+\b")
_MAX_DEPTH = 8
LINE_BASE = 10000  # files are shorter than this; line numbers carry the file index


def glsl_dir() -> Path:
    """glsph/glsl when installed, ../glsl in a source checkout."""
    here = Path(__file__).resolve().parents[1]      # the glsph package
    for candidate in (here / "glsl", here.parent / "glsl"):
        if (candidate / "common.glsl").is_file():
            return candidate
    raise ShaderError(f"glsl/ shader folder not found next to {here}")


class Source:
    """The expanded text of one stage and the files it came from (index = #line source number)."""

    def __init__(self, name: str, defines: dict | None = None, directory: Path | None = None):
        self.directory = Path(directory) if directory else glsl_dir()
        self.name = name
        self.defines = dict(defines or {})
        self.files: list[str] = []
        self.declared: set[str] = set()       # macros the files say they read
        self._lines: dict[str, list[str]] = {}
        lines = self._read(name)
        if not lines or not lines[0].startswith("#version"):
            raise ShaderError(f"{name}:1: the first line of a stage must be #version")
        out = [lines[0]]
        for key, value in sorted(self.defines.items()):
            out.append(f"#define {key} {_glsl_literal(value)}" if value is not True else f"#define {key}")
        out.extend(self._expand(name, lines, start=1, depth=0))
        self.text = "\n".join(out) + "\n"

    def _read(self, name):
        path = self.directory / name
        if not path.is_file():
            raise ShaderError(f"shader file {name} not found in {self.directory}")
        lines = path.read_text().splitlines()
        self._lines[name] = lines
        for line in lines:
            match = _MACROS.match(line)
            if match:
                self.declared.update(_NAME.findall(match.group(1)))
        return lines

    def _expand(self, name, lines, start, depth):
        if depth > _MAX_DEPTH:
            raise ShaderError(f"{name}: #include nested deeper than {_MAX_DEPTH} (a cycle?)")
        index = len(self.files)
        self.files.append(name)
        base = index * LINE_BASE
        out = [f"#line {base + start + 1} {index}"]
        for number, line in enumerate(lines[start:], start=start + 1):
            match = _INCLUDE.match(line)
            if match:
                child = match.group(1)
                out.extend(self._expand(child, self._read(child), start=0, depth=depth + 1))
                out.append(f"#line {base + number + 1} {index}")
            else:
                out.append(line)
        return out

    def locate(self, source_index: int, line: int) -> tuple[str, int]:
        """(file, line) of a driver location; the line number carries the file index."""
        index, line = divmod(line, LINE_BASE)
        if 0 <= index < len(self.files):
            return self.files[index], line
        return self.name, line

    def excerpt(self, file: str, line: int, context: int = 2) -> str:
        lines = self._lines.get(file, [])
        lo, hi = max(1, line - context), min(len(lines), line + context)
        return "\n".join(f"{'>' if k == line else ' '} {k:4d} | {lines[k - 1]}" for k in range(lo, hi + 1))

    def numbered(self) -> str:
        """The expanded text with line numbers, for debugging."""
        return "\n".join(f"{k:4d}: {line}" for k, line in enumerate(self.text.splitlines(), 1))


def _glsl_literal(value):
    if isinstance(value, bool):
        return "1" if value else "0"
    return str(value)


# Mesa: "0:12(5): error: ...", NVIDIA: "0(12) : error C1008: ...".
_LOCATION = re.compile(r"(?m)^\s*(?:ERROR:\s*)?(\d+)(?::(\d+)\(\d+\)|\((\d+)\))\s*:\s*(.*)$")


def explain(message: str, sources: dict) -> str:
    """Rewrite a driver's compile log in terms of .glsl files and lines."""
    found = []
    for match in _LOCATION.finditer(message):
        index = int(match.group(1))
        line = int(match.group(2) or match.group(3))
        found.append((index, line, match.group(4).strip()))
    if not found:
        return message.strip()
    parts = []
    for stage, source in sources.items():
        if stage.lower() not in message.lower() and len(sources) > 1:
            continue
        for index, line, text in found:
            file, line = source.locate(index, line)
            parts.append(f"{file}:{line}: {text}\n{source.excerpt(file, line)}")
        break
    return "\n".join(parts) if parts else message.strip()


def declared_macros(vertex: str, fragment: str) -> set:
    """The macros the files of a vertex + fragment program declare."""
    return Source(vertex).declared | Source(fragment).declared


def build_program(ctx, vertex: str, fragment: str, defines: dict | None = None, cache: dict | None = None,
                  optional: dict | None = None):
    """Compile and link vertex + fragment files; ShaderError maps failures to files and lines.
    `defines` must each be declared by a file of the program; `optional` ones are
    injected where declared and dropped elsewhere."""
    import moderngl
    defines = dict(defines or {})
    key = (vertex, fragment, tuple(sorted(defines.items())), tuple(sorted((optional or {}).items())))
    if cache is not None and key in cache:
        return cache[key]
    declared = declared_macros(vertex, fragment)
    unread = sorted(set(defines) - declared)
    if unread:
        raise ShaderError(f"{vertex} + {fragment}: no file declares the macro(s) {', '.join(unread)} "
                          f"(each file lists the macros it reads in a '// Macros:' line); declared: "
                          f"{', '.join(sorted(declared)) or 'none'}")
    defines.update({k: v for k, v in (optional or {}).items() if k in declared and k not in defines})
    sources = {"vertex": Source(vertex, defines), "fragment": Source(fragment, defines)}
    try:
        prog = ctx.program(vertex_shader=sources["vertex"].text, fragment_shader=sources["fragment"].text)
    except moderngl.Error as exc:
        message = str(exc)
        # moderngl heads the log with the failing stage's name ("vertex_shader");
        # the driver's own text may mention the other stage, so do not search it
        stage = "vertex" if "vertex_shader" in message else "fragment"
        if "link" in message.lower() and "compile" not in message.lower():
            raise ShaderError(f"linking {vertex} + {fragment} failed: {message.strip()}") from None
        detail = explain(message, {stage: sources[stage]})
        raise ShaderError(f"compiling {sources[stage].name} failed:\n{detail}") from None
    if cache is not None:
        cache[key] = prog
    return prog


def set_uniforms(program, values: dict | None = None, **more):
    """Set the uniforms the program kept (the compiler drops unused ones, so callers
    may hand every program the same values): bytes as they are, numpy arrays as raw
    float32 (matrices already column-major), anything else by value."""
    import numpy as np
    for name, value in {**(values or {}), **more}.items():
        if name not in program:
            continue
        if isinstance(value, bytes):
            program[name].write(value)
        elif isinstance(value, np.ndarray):
            program[name].write(np.ascontiguousarray(value, dtype=np.float32).tobytes())
        else:
            program[name].value = value
