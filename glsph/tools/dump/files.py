"""The files of a dump: each written whole under a temporary name and renamed, a
journal (dump.incomplete) while the dump is incomplete, the manifest last; an old
dump in the folder is removed file by file, any other content refused."""
from __future__ import annotations

import io
import json
import os
from pathlib import Path

import numpy as np

from ...model.errors import GlsphError, ParameterError
from ...model.files import write_atomic
from .layout import WRITTEN_BY

FORMAT = "glsph-dump"
VERSION = 1
MANIFEST = "manifest.json"
JOURNAL = "dump.incomplete"


def _plain_name(name: str) -> bool:
    return bool(name) and "/" not in name and "\\" not in name and name not in (".", "..")


def _previous_dump(directory: Path):
    """The files of an old dump in directory (complete or interrupted), or None if it holds none."""
    names, found = set(), False
    manifest, journal = directory / MANIFEST, directory / JOURNAL
    if manifest.is_file():
        try:
            data = json.loads(manifest.read_text())
        except (OSError, ValueError):
            data = None
        if isinstance(data, dict) and data.get("format") == FORMAT:
            names |= set(data.get("files", {})) | {MANIFEST}
            found = True
    if journal.is_file():
        names |= {line.strip() for line in journal.read_text().splitlines()[1:] if line.strip()}
        names |= {JOURNAL}
        found = True
    return {n for n in names if _plain_name(n)} if found else None


class Writer:
    """Writes one dump into a folder: atomic files, a journal while incomplete, manifest last."""

    def __init__(self, directory):
        self.directory = Path(directory)
        self.files: dict[str, dict] = {}
        self.bytes = 0
        self.directory.mkdir(parents=True, exist_ok=True)
        entries = {e for e in os.listdir(self.directory)}
        if entries:
            old = _previous_dump(self.directory)
            if old is None:
                raise ParameterError(f"dump folder {self.directory} is not empty and holds no glsph dump "
                                     f"(no {MANIFEST} or {JOURNAL}): give an empty or new folder")
            # the journal first, so that a dump interrupted while clearing is still recognised
            self._write_journal(old)
            (self.directory / MANIFEST).unlink(missing_ok=True)
            for name in old - {JOURNAL}:
                (self.directory / name).unlink(missing_ok=True)
                for tmp in self.directory.glob(f".{name}.*.tmp"):
                    tmp.unlink(missing_ok=True)
        self._write_journal(set())

    def _write_journal(self, names):
        text = "glsph dump in progress (or interrupted): the files written so far\n" + \
               "".join(f"{n}\n" for n in sorted(names))
        self._atomic(JOURNAL, text.encode())

    def _atomic(self, name: str, data: bytes):
        write_atomic(self.directory / name, data)

    def _add(self, name: str, data: bytes, info: dict):
        if name in self.files:
            raise GlsphError(f"dump file {name} written twice")
        # pass_ names the field's pass; a field the pass writes beside its own is filed under it
        info = {("pass" if key == "pass_" else key): (WRITTEN_BY.get(value, value) if key == "pass_" else value)
                for key, value in info.items()}
        with open(self.directory / JOURNAL, "a") as journal:   # named before it exists
            journal.write(name + "\n")
        self._atomic(name, data)
        self.files[name] = info
        self.bytes += len(data)

    def npy(self, name: str, array, holds: str, **info):
        array = np.ascontiguousarray(array)
        buf = io.BytesIO()
        np.save(buf, array, allow_pickle=False)
        self._add(name, buf.getvalue(), {"holds": holds, "shape": list(array.shape),
                                         "dtype": str(array.dtype), **info})

    def png(self, name: str, image, holds: str, **info):
        buf = io.BytesIO()
        image.save(buf, format="PNG", compress_level=3)
        self._add(name, buf.getvalue(), {"holds": holds, "size": list(image.size), **info})

    def text(self, name: str, text: str, holds: str, **info):
        self._add(name, text.encode(), {"holds": holds, **info})

    def finish(self, manifest: dict):
        manifest["files"] = self.files
        self._atomic(MANIFEST, (json.dumps(_jsonable(manifest), indent=1, allow_nan=False) + "\n").encode())
        (self.directory / JOURNAL).unlink()


def _jsonable(value):
    """Plain JSON: numpy scalars to Python, non-finite floats to strings ("nan", "inf")."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if np.isfinite(value) else str(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def load_manifest(directory) -> dict:
    """The manifest of a complete dump; GlsphError for an incomplete or missing one."""
    directory = Path(directory)
    if (directory / JOURNAL).exists():
        raise GlsphError(f"{directory} holds an incomplete dump ({JOURNAL} is still there)")
    try:
        data = json.loads((directory / MANIFEST).read_text())
    except FileNotFoundError:
        raise GlsphError(f"{directory} holds no dump ({MANIFEST} missing)") from None
    if data.get("format") != FORMAT:
        raise GlsphError(f"{directory / MANIFEST} is not a glsph dump manifest")
    return data
