"""Shader debugging dumps: every intermediate texture of one step, on disk.

`dump(sim, DIR)` (also `glsph dump SCENE --step K --out DIR`)
runs the passes of the next step one at a time and writes, for every pass
that ran:

- each attachment of its atlas as `.npy`, exactly as the GPU holds it (the
  tiled atlas, GL's row 0 first), and the reassembled field `[z, y, x(, c)]`;
- a PNG montage per texture channel: the four attachments as the GPU holds
  them, every slice's tile outlined and labelled `k=`, texels that belong to
  no slice hatched, a colour bar with the value range;
- both (or, for Verlet, all three) particle state sets as `.npy` rows, and
  which one is current;
- with `oracle=True`: glsph.reference.oracle's float64 field for each GPU field, the
  difference as `.npy` and PNG, and a table of max and relative errors per
  field, component and slice with the worst cells named (errors.md, and in
  the manifest);
- `manifest.json`, last: the layout, where each slice lives, the channel
  meanings, the cell centres, the parameters, the GL renderer and, for every
  file, what it holds.

The layout is never assumed: the atlas's own `layout.assemble` is run on a
probe (every texel holding its own index), which says for each cell of the
field which texel it comes from; the manifest's slice table is read off it.

Every file is written under a temporary name and renamed. While a dump is
being written, DIR holds `dump.incomplete`, a journal of the files written so
far; `manifest.json` is written last and the journal then removed. So a
folder with `manifest.json` and no journal is a complete dump, and a new dump
into a folder that holds an old (or interrupted) one first removes exactly
that dump's files. A non-empty folder holding no dump is refused.

`dump_on_failure(sim, DIR, reason)` is for the health check: it dumps the
failing state's fields and state sets with the reason in the manifest, and
never raises; `failure_hook(DIR)` makes it a `Simulation.failure_hooks` entry.

The modules: layout (the fields and where their texels are), files (the atomic
writer, the journal and the manifest), montage (the pictures), oracle_errors
(the comparison with the oracle), driver (running the passes: the dump as a
whole), record (the files written from what the passes left) and command
(`glsph dump`).
"""
from .command import add_parser, run
from .driver import capture, dump, dump_on_failure, failure_hook, plan
from .files import FORMAT, JOURNAL, MANIFEST, VERSION, Writer, load_manifest
from .layout import COMPONENTS, FIELD_PASSES, PASSES, decode, slice_table, texel_map
from .montage import colorize, montage, value_range
from .oracle_errors import errors_markdown, field_errors, state_errors

__all__ = ["add_parser", "run", "capture", "dump", "dump_on_failure", "failure_hook", "plan", "FORMAT", "JOURNAL",
           "MANIFEST", "VERSION", "Writer", "load_manifest", "COMPONENTS", "FIELD_PASSES", "PASSES", "decode",
           "slice_table", "texel_map", "colorize", "montage", "value_range", "errors_markdown", "field_errors",
           "state_errors"]
