"""The render as one H.264 MP4 (`glsph render --video`), made from the PNG frames at the end.

imageio-ffmpeg carries its own ffmpeg binary, so `pip install 'glsph[video]'` is all a
machine needs; without it the render writes its PNGs and GIF and says what to install.
The video is encoded from the frames on disk, not as they are drawn, so a resumed run
gives the same video as an uninterrupted one. yuv420p (what every player decodes) needs
an even width and height: an odd one gets a last column or row repeated, never a rescale.
"""
from __future__ import annotations

from fractions import Fraction

import numpy as np
from PIL import Image

from ..model.errors import OutputError
from ..model.files import atomic_target

INSTALL = "pip install 'glsph[video]'"
QUALITY = 7             # imageio-ffmpeg's 0-10 scale: x264's crf 15, crisp particles at ~1 MB for the cup


def available() -> bool:
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def missing_message() -> str:
    return f"--video needs imageio-ffmpeg, which is not installed ({INSTALL}); writing the PNG frames and GIF only"


def _even(frame: np.ndarray) -> np.ndarray:
    height, width = frame.shape[:2]
    return np.pad(frame, ((0, height % 2), (0, width % 2), (0, 0)), mode="edge")


def write_mp4(path, frame_paths, fps: float):
    """frame_paths (PNG) as an H.264 MP4 at `fps` frames per second, written atomically."""
    import imageio_ffmpeg
    frame_paths = list(frame_paths)
    if not frame_paths:
        return
    with Image.open(frame_paths[0]) as first:
        width, height = first.size
    size = (width + width % 2, height + height % 2)
    try:
        with atomic_target(path) as tmp:
            # the temporary's name ends in .tmp, so the container is named, not guessed
            writer = imageio_ffmpeg.write_frames(
                str(tmp), size, fps=Fraction(fps).limit_denominator(100000), codec="libx264", quality=QUALITY,
                macro_block_size=1, output_params=["-f", "mp4", "-movflags", "+faststart"],
                ffmpeg_log_level="error")
            writer.send(None)
            try:
                for frame_path in frame_paths:
                    with Image.open(frame_path) as image:
                        writer.send(np.ascontiguousarray(_even(np.asarray(image.convert("RGB")))))
            finally:
                writer.close()
    except (OSError, RuntimeError) as exc:      # imageio-ffmpeg reports ffmpeg's failures as RuntimeError
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise OutputError(f"cannot write {path}: {reason}") from None
