"""Output files of a render: PNG frames, frames.json and the animated GIF.

Every file is written whole or not at all (glsph.model.files.write_atomic), so an
interrupted run never leaves a truncated PNG or an unparsable frames.json.
"""
from __future__ import annotations

import io
import json
import re
from pathlib import Path

from PIL import Image

from ..model.files import write_atomic

FRAME_PATTERN = "frame_{:05d}.png"
SURFACE_PATTERN = "surface_{:05d}.ply"     # --export mesh: the frame's surface (glsph.mesh)
LOG_NAME = "frames.json"


def remove_stale_temporaries(folder):
    """Delete the temporaries a killed run left (".NAME.XXXX.tmp", "NAME.XXXX.tmp", ".NAME.XXXX.tmp.usdc")."""
    for tmp in Path(folder).glob("*.tmp*"):
        if _TEMPORARY.match(tmp.name):
            tmp.unlink(missing_ok=True)


# the USD writer picks its format by the extension, so its temporary ends in .tmp.usdc
_TEMPORARY = re.compile(r"^\.?[\w.-]+\.(png|gif|json|ply|vtk|npz|mp4|usdc)\.\w+\.tmp(\.usdc)?$")


def write_png(path, image: Image.Image):
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=False)
    write_atomic(path, buffer.getvalue())


def write_gif(path, frame_paths, fps: float):
    """An endlessly looping GIF of the frames; each gets its own adaptive palette."""
    frames = [Image.open(p).convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
              for p in frame_paths]
    if not frames:
        return
    buffer = io.BytesIO()
    frames[0].save(buffer, format="GIF", save_all=True, append_images=frames[1:],
                   duration=max(20, round(1000.0 / fps)), loop=0, disposal=1)
    write_atomic(path, buffer.getvalue())


class FrameLog:
    """frames.json: the run's settings, one entry per frame written, the last checkpoint.

    Rewritten whole after every frame, so it always describes exactly the frames
    on disk and the checkpoint a resume would start from.
    """

    def __init__(self, folder, header: dict, frames=None, checkpoint=None):
        self.path = Path(folder) / LOG_NAME
        self.header = header
        self.frames = list(frames or [])
        self.checkpoint = checkpoint

    @classmethod
    def read(cls, folder):
        path = Path(folder) / LOG_NAME
        data = json.loads(path.read_text())
        frames = data.pop("frames", [])
        checkpoint = data.pop("checkpoint", None)
        return cls(folder, data, frames, checkpoint)

    def add(self, entry: dict):
        self.frames = [f for f in self.frames if f["index"] < entry["index"]] + [entry]

    def truncate(self, last_index: int):
        """Forget frames after last_index (a resume renders them again)."""
        self.frames = [f for f in self.frames if f["index"] <= last_index]

    def write(self):
        data = dict(self.header, frames=self.frames, checkpoint=self.checkpoint)
        text = json.dumps(data, indent=1)
        text = _FLAT_LIST.sub(lambda m: "[" + " ".join(m.group(1).split()) + "]", text)
        write_atomic(self.path, (text + "\n").encode())


# a list of numbers on one line: "grid": [32, 32, 32] rather than five lines
_FLAT_LIST = re.compile(r"\[\s*([-+0-9.eE,\s]*?)\s*\]")
