"""`glsph bench`: time per step against error, and the paper's Figure 4.

For a sweep of configurations, on the same particle state: time (the whole step by
wall clock, median after warm-up; each pass by GL timer queries and by fenced wall
clock, timing.py); error (glsph.tools.accuracy: `Simulation.evaluate` against
Müller's float64 direct sums, `glsph.reference.baseline.evaluate` with the same wall field:
force per mass of each term and of the total in units of |g|, RMS, p99 and net;
density against rho_0 and against the reference's own compression; near walls and
inside; the old relative L2 stays as a column); non-finite values in the fields,
the terms and the state after the timed steps (float16 overflow); and the CPU
baseline `glsph.reference.baseline.step` on the same state, a speed ratio measured in the run.

States (glsph.tools.accuracy, direct-sum runs cached in the output folder): the cup and
the tank settled by the direct sums, the cup mid-pour, the dam break at T = 1, a
random cloud with surface tension, the stiff lattice block; for timing against the
particle count, the jittered `block` (17x12x12 = 2448 particles at spacing 0.04,
28x19x19 = 10108 at 4x the density). The Pareto front: ms per step of the cup
against the force error in g RMS over the settled cup and tank together. Outputs
in --out: results.csv, results.md, bench_pareto.png, bench_figure4.png, machine.json.

The modules: sweep (the cases), measure (the benchmark run), timing (a pipeline
observer per pass), results (the columns, the machine, results.csv), report
(results.md), plots (the two figures), command (`glsph bench`, scripts/bench.py),
peers (`glsph bench --peers`: the same step in Taichi and Warp beside glsph, the optional
extra .[peers]), roofline (each pass's counted work against this machine's throughput,
scripts/roofline.py).
"""
from .command import add_parser, main, run_command
from .measure import Bench, Settings, rel_errors, run
from .plots import rebuild, write_outputs
from .report import describe, pareto_front, report
from .results import BASE_KNOBS, COLUMNS, PAPER_FPS, TERMS, machine, read_csv, write_csv
from .sweep import KNOBS, PAPER_SUMMANDS, QUICK_KNOBS, Case, case, case_params, sweep
from .timing import PassTimer, time_simulation

__all__ = ["add_parser", "main", "run_command", "Bench", "Settings", "rel_errors", "run", "rebuild", "write_outputs",
           "describe", "pareto_front", "report", "BASE_KNOBS", "COLUMNS", "PAPER_FPS", "TERMS", "machine", "read_csv",
           "write_csv", "KNOBS", "PAPER_SUMMANDS", "QUICK_KNOBS", "Case", "case", "case_params",
           "sweep", "PassTimer", "time_simulation"]
