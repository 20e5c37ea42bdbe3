"""`python3 -m glsph ...` is the `glsph` command (no PATH or shim needed)."""
from .cli import main

raise SystemExit(main())
