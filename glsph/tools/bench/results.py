"""What one run of `glsph bench` records: the columns of results.csv, the machine it
ran on, and the CSV itself (read back for --report-only)."""
from __future__ import annotations

import csv
import io
import math
import os
import platform
import time
from pathlib import Path

import numpy as np

from ...model.files import write_atomic

PAPER_FPS = {16: 14.5, 32: 12.0, 64: 2.3}          # GeForce 6800 GT, the cup, 2400 particles, h = 0.2
PAPER_CARD = "GeForce 6800 GT"
GOAL_FACTOR = {16: 2.0, 32: 2.0, 64: 1.0}           # the goals: 2x the paper at 16^3 and 32^3, 1x at 64^3
# what every row names: Params fields and the scheme (other knobs go into the row's "knobs" column)
BASE_KNOBS = ("precision", "sampling", "pressure_kernel", "self_correction", "scheme")
# relative errors (the old headline): L2 over the particles and p99 of |g - r| / max(|r|, rms |r|)
TERMS = (("density", "density"), ("pressure", "pressure_force"), ("viscosity", "viscosity_force"),
         ("surface", "surface_force"), ("acceleration", "acceleration"), ("force", "force_per_mass"))
ACCURACY = (["total_g_rms", "total_g_p99", "total_net_g", "total_ref_g_rms"]
            + [f"{t}_g_{s}" for t in ("pressure", "viscosity", "surface") for s in ("rms", "p99")]
            + ["pressure_ref_g_rms", "density_rms", "density_p99", "compression_rms", "density_vs_compression",
               "wall_particles", "density_rms_wall", "density_rms_inside", "total_g_rms_wall", "total_g_rms_inside"])
SETTLED_COLUMNS = ["cup_g_rms", "tank_g_rms", "settled_g_rms"]
PASSES = ("density", "color", "force", "integrate", "other")
COLUMNS = (["group", "state", "particles", "n", "grid", "h", "h_dx", "neighbours_mean", "neighbours_max",
            *BASE_KNOBS, "knobs", "ms_step", "ms_step_min", "fps", "steps_timed"]
           + ["ms_" + p for p in PASSES] + ["passes"] + ["fenced_" + p for p in PASSES]
           + ACCURACY + SETTLED_COLUMNS
           + [f"{t}_rel_{m}" for t, _ in TERMS for m in ("l2", "p99")]
           + ["nonfinite", "reference", "baseline_ms", "speedup", "load", "note"])
INTEGER = ("particles", "n", "steps_timed", "nonfinite", "wall_particles")
PARETO_ERROR = "settled_g_rms"


def _source() -> str:
    """The git commit the code came from (+ "dirty" with uncommitted changes), or $GLSPH_COMMIT."""
    import subprocess
    root = Path(__file__).resolve().parents[3]
    try:
        head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, timeout=10)
        if head.returncode == 0:
            dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=10).stdout.strip()
            return head.stdout.strip() + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        pass
    return os.environ.get("GLSPH_COMMIT", "unknown")


def machine(ctx) -> dict:
    from ... import __version__
    info = ctx.info
    return {"renderer": info.get("GL_RENDERER", "?"), "vendor": info.get("GL_VENDOR", "?"),
            "version": info.get("GL_VERSION", "?"), "cpus": os.cpu_count(),
            "python": f"Python {platform.python_version()}, numpy {np.__version__}",
            "glsph": f"{__version__} ({_source()})", "date": time.strftime("%Y-%m-%d %H:%M")}


def write_csv(rows: list, path: Path):
    text = io.StringIO(newline="")
    w = csv.DictWriter(text, fieldnames=COLUMNS, extrasaction="ignore")
    w.writeheader()
    for row in rows:
        w.writerow({k: _csv(row.get(k)) for k in COLUMNS})
    write_atomic(path, text.getvalue().encode())


def _csv(value):
    if value is None:
        return ""
    if isinstance(value, float):
        return "nan" if math.isnan(value) else float.__repr__(value)   # round-trips exactly: --report-only == the run
    return value


def read_csv(path) -> list:
    """Rows of results.csv with numbers and booleans back as Python values."""
    rows = []
    with open(path, newline="") as f:
        for raw in csv.DictReader(f):
            row = {}
            for k, v in raw.items():
                if v in ("True", "False"):
                    row[k] = v == "True"
                elif v == "":
                    continue
                else:
                    try:
                        row[k] = int(v) if k in INTEGER else float(v)
                    except ValueError:
                        row[k] = v
            rows.append(row)
    return rows
