"""`glsph stress --quick`: the report, the plots, and a bound that holds."""
import subprocess
import sys

import numpy as np
from PIL import Image


def test_stress_quick(tmp_path):
    out = tmp_path / "stress"
    result = subprocess.run([sys.executable, "-m", "glsph", "stress", "--quick", "--out", str(out)],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    report = (out / "stress.md").read_text()
    assert "Largest stable dt" in report and "Long run: tank" in report
    row = next(line for line in report.splitlines() if line.startswith("| tank | 16"))
    bound, stable = (float(c) for c in row.split("|")[3:5])
    assert stable >= bound, "the CFL bound should be conservative: a dt at the bound must hold"
    series = np.load(out / "tank_series.npz")
    assert series["lost"].max() == 0 and np.isfinite(series["max_speed"]).all()
    for name in ("stress_dt.png", "stress_tank.png"):
        with Image.open(out / name) as image:
            assert image.size[0] > 500 and len(set(image.convert("L").getdata())) > 2
