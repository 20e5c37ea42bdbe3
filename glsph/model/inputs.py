"""The input layer: every value that comes from outside glsph is checked here.

CLI `--set` values, TOML scenes, `Params.create`, the arrays given to
`Simulation(...)` and checkpoint files all pass through these functions, one
rule per kind of value:

- number(key, v, lo, hi): a real number (not a bool, not a string), finite,
  inside the range; `integer=True` also wants a whole number.
- vector(key, v, length): a list, tuple or 1-D array of that many numbers;
  a string is never read character by character.
- choice(key, v, allowed), boolean(key, v), string(key, v).
- table(key, v) / tables(key, v): a TOML `[key]` table against a `[[key]]`
  array of tables, each error saying which one to write.
- particle_array(key, v, count): an (N, 3) array of finite numbers.
- parse_override(text): one `--set key=value`, the value read as TOML.

Every failure is a ParameterError whose message names the key, the value
given and what was expected. A key made by `Key(section, field, index)`
remembers where it sits in a TOML file, so `Source.locate` can add the file
and line.
"""
from __future__ import annotations

import math
import numbers
import re
import tomllib

import numpy as np

from .errors import ParameterError

# The most particles a scene may create: state textures of 3163^2 texels, a
# few hundred MB of host arrays while the scene is built.
MAX_PARTICLES = 10_000_000


class Key(str):
    """A key as shown in messages ("[[block]] 2 spacing"), with its TOML location."""

    def __new__(cls, section, field=None, index=None):
        if section is None:
            text = field
        elif index is None:
            text = f"[{section}]" + (f" {field}" if field else "")
        else:
            text = f"[[{section}]] {index + 1}" + (f" {field}" if field else "")
        self = super().__new__(cls, text)
        self.section, self.field, self.index = section, field, index
        return self

    def sub(self, field):
        """The key of a field inside this table."""
        return Key(self.section, field if self.field is None else f"{self.field}.{field}", self.index)


def show(value, limit=60) -> str:
    """repr() on one line, cut to a readable length (a value may be a huge array)."""
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def fail(key, value, expected):
    raise ParameterError(f"{key} = {show(value)}: expected {expected}", key=key)


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _range_text(lo, hi, lo_open=False) -> str:
    if lo is None and hi is None:
        return ""
    left = "(" if lo_open else "["
    return f" in {left}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"


def number(key, value, lo=None, hi=None, *, lo_open=False, integer=False):
    """A finite real number in [lo, hi] ((lo, hi] with lo_open); an int with integer."""
    kind = "an integer" if integer else "a finite number"
    expected = kind + _range_text(lo, hi, lo_open)
    if not _real(value):
        fail(key, value, expected)
    try:
        as_float = float(value)
    except (OverflowError, ValueError):
        fail(key, value, expected)
    if not math.isfinite(as_float):
        fail(key, value, expected)
    if integer:
        if not (isinstance(value, numbers.Integral) or as_float.is_integer()):
            fail(key, value, expected)
        value = int(value)
    else:
        value = as_float
    if lo is not None and (value <= lo if lo_open else value < lo):
        fail(key, value, expected)
    if hi is not None and value > hi:
        fail(key, value, expected)
    return value


def vector(key, value, length=3, *, integer=False):
    """A tuple of `length` finite numbers (ints with integer) from a list, tuple or 1-D array."""
    kind = "integers" if integer else "finite numbers"
    expected = f"{length} {kind} [{', '.join('xyz'[:length]) if length <= 3 else '...'}]"
    if isinstance(value, np.ndarray):
        value = value.tolist() if value.ndim == 1 else value
    if not isinstance(value, (list, tuple)) or len(value) != length:
        fail(key, value, expected)
    out = []
    for c in value:
        if not _real(c) or not math.isfinite(_finite_or_inf(c)):
            fail(key, value, expected)
        if integer and not (isinstance(c, numbers.Integral) or float(c).is_integer()):
            fail(key, value, expected)
        out.append(int(c) if integer else float(c))
    return tuple(out)


def _finite_or_inf(c) -> float:
    try:
        return float(c)
    except (OverflowError, ValueError):
        return math.inf


def boolean(key, value) -> bool:
    if not isinstance(value, bool):
        fail(key, value, "true or false")
    return value


def choice(key, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        fail(key, value, "one of " + ", ".join(repr(a) for a in allowed))
    return value


def string(key, value) -> str:
    if not isinstance(value, str):
        fail(key, value, "a string")
    return value


def table(key, value) -> dict:
    """A TOML [key] table (a dict)."""
    if isinstance(value, list) and all(isinstance(v, dict) for v in value):
        raise ParameterError(f"{key} is an array of tables [[{_bare(key)}]]: expected one table, "
                             f"written [{_bare(key)}]", key=key)
    if not isinstance(value, dict):
        fail(key, value, f"a table [{_bare(key)}]")
    return value


def tables(key, value) -> list:
    """A TOML [[key]] array of tables (a list of dicts)."""
    if isinstance(value, dict):
        raise ParameterError(f"{key} is a single table [{_bare(key)}]: expected an array of tables, "
                             f"written [[{_bare(key)}]] (one per entry)", key=key)
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        fail(key, value, f"an array of tables [[{_bare(key)}]]")
    return value


def _bare(key) -> str:
    return getattr(key, "section", None) or str(key).strip("[]")


def known_keys(key, value, allowed) -> dict:
    table(key, value)
    unknown = [k for k in value if k not in allowed]
    if unknown:
        raise ParameterError(f"unknown key(s) {sorted(map(str, unknown))} in {key}; allowed: {sorted(allowed)}",
                             key=Key(getattr(key, "section", None), str(unknown[0]), getattr(key, "index", None)))
    return value


def particle_array(key, value, count=None, columns=3) -> np.ndarray:
    """A float64 (N, columns) array of finite numbers (N = count when given)."""
    want = f"an array of shape ({count if count is not None else 'N'}, {columns}) of finite numbers"
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        fail(key, value, want)
    if arr.dtype.kind not in "biuf" or arr.ndim != 2 or arr.shape[1] != columns \
            or (count is not None and arr.shape[0] != count):
        raise ParameterError(f"{key} must have shape {want[12:]}, got shape {arr.shape} of {arr.dtype}", key=key)
    arr = arr.astype(np.float64)
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{key} of particle {i} is not finite ({arr[i].tolist()}); "
                             f"{int(bad.sum())} particle(s) have NaN or infinite {key}", key=key)
    return arr


def flags(key, value, count) -> np.ndarray:
    """A bool array of `count` entries (bools, or 0 and 1)."""
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        fail(key, value, f"{count} booleans")
    if arr.dtype.kind not in "biu" or arr.size != count or not np.isin(arr, (0, 1)).all():
        fail(key, value, f"{count} booleans (or 0/1)")
    return arr.reshape(count).astype(bool)


def times(key, value, count) -> np.ndarray:
    """`count` times: numbers, +-inf allowed (inf: never), NaN not."""
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        fail(key, value, f"{count} numbers")
    if arr.dtype.kind not in "biuf" or arr.size != count:
        fail(key, value, f"{count} numbers (inf for never)")
    arr = arr.reshape(count).astype(np.float64)
    if np.isnan(arr).any():
        raise ParameterError(f"{key} must not be NaN (use inf for never); "
                             f"particle {int(np.flatnonzero(np.isnan(arr))[0])} is", key=key)
    return arr


class Source:
    """A TOML file's text, to find the line a key was written on."""

    _HEADER = re.compile(r"^\s*\[\[?\s*([A-Za-z0-9_.\"'-]+)\s*\]\]?\s*(#.*)?$")

    def __init__(self, path, text: str):
        self.path, self.lines = str(path), text.splitlines()

    def line(self, section=None, field=None, index=None):
        """1-based line of `field` in the (index-th) [section] / [[section]]; the
        header's line when the field is not written there; None if not found."""
        start, seen = 0, -1
        if section is not None:
            for n, text in enumerate(self.lines):
                m = self._HEADER.match(text)
                if m and m.group(1).strip("\"'") == section:
                    seen += 1
                    if seen == (index or 0):
                        start = n + 1
                        break
            else:
                return None
        name = (field or "").split(".")[0]
        for n in range(start, len(self.lines)):
            if self._HEADER.match(self.lines[n]):
                break
            if name and re.match(rf"^\s*[\"']?{re.escape(name)}[\"']?\s*=", self.lines[n]):
                return n + 1
        return start if section is not None else None

    def locate(self, exc: ParameterError) -> ParameterError:
        """The same error with "path:line: " in front."""
        key = getattr(exc, "key", None)
        line = self.line(key.section, key.field, key.index) if isinstance(key, Key) else None
        if line is None and key is not None:
            line = self.line(None, str(key)) or self.line("params", str(key))
        where = f"{self.path}:{line}" if line else self.path
        return ParameterError(f"{where}: {exc}", key=key)


def parse_override(text: str) -> tuple:
    """`key=value`, the value read as TOML (h=0.15, n=64, gravity=[0,-9.81,0], flag=true);
    a bare word that is not TOML is taken as a string (integrator=verlet)."""
    key, sep, raw = text.partition("=")
    key, raw = key.strip(), raw.strip()
    if not sep or not key or not raw:
        raise ParameterError(f"--set expects key=value, got {text!r}")
    if "\n" in raw or "\r" in raw:     # a second line would be a second, silently ignored, TOML key
        raise ParameterError(f"--set {key}: the value must be one line, got {raw!r}")
    try:
        value = tomllib.loads(f"value = {raw}")["value"]
    except tomllib.TOMLDecodeError:
        if not raw.replace("_", "").isalnum():
            raise ParameterError(f"--set {key}: {raw!r} is not a TOML value (number, true/false, "
                                 f"[list] or \"string\")") from None
        value = raw
    return key, value
