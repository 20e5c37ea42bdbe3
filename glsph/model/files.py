"""Files written whole or not at all: every output of glsph (frames, checkpoints,
meshes, particle files, dumps) goes to a temporary name in the same folder and is
then os.replace'd over the final name (atomic on POSIX and Windows), so an
interrupted run never leaves a truncated file under a final name."""
from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_atomic(path, data: bytes | None = None, write=None, prefix: str = "."):
    """Write `data`, or call write(binary_file), into `path` atomically. The temporary is
    named "<prefix>NAME.XXXX.tmp" in the same folder and is removed on any failure."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f"{prefix}{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            if write is not None:
                write(f)
            else:
                f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())     # mkstemp makes 0600; give what open() would
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextmanager
def atomic_target(path, suffix: str = ".tmp", prefix: str = "."):
    """For a writer that wants a file name (ffmpeg, USD): yields a temporary path beside
    `path`, "<prefix>NAME.XXXX<suffix>", renamed over `path` when the block ends without
    error and removed otherwise. A suffix other than ".tmp" lets a writer that goes by the
    extension pick the format (".tmp.usdc")."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f"{prefix}{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
