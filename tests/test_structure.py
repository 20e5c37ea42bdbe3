"""The package's shape: its layers import only downward, no tool imports the CLI, and
every module and function is of a size one can read at once.

    model < gpu < reference < passes < sim < mesh < render < tools < cli

(reference sits beside gpu: it imports the model only). Every import in every
module counts, those inside functions too, since a lazy import is still a
dependency. Mutation caught: `from ..tools import dump` in glsph/sim/simulation.py
(the cycle this order forbids) fails it."""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "glsph"
ORDER = {"model": 0, "gpu": 1, "reference": 1, "passes": 2, "sim": 3, "mesh": 4, "render": 5, "tools": 6,
         "cli": 7, "__main__": 8}
TOP = {"__init__": 4}   # glsph/__init__.py exports from model and sim


def layer_of(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def imports(path: Path):
    module = ".".join(path.relative_to(ROOT.parent).with_suffix("").parts)
    package = module.rsplit(".", 1)[0] if not module.endswith("__init__") else module[:-len(".__init__")]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level:
            base = package.split(".")
            base = base[:len(base) - node.level + 1]
            target = ".".join(base + ([node.module] if node.module else []))
            for alias in node.names:
                yield module, target if node.module else f"{target}.{alias.name}", node.lineno
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            for name in names:
                if name == "glsph" or name.startswith("glsph."):
                    yield module, name, node.lineno


def rank(layer: str) -> int:
    return ORDER.get(layer, TOP.get(layer, -1))


def test_every_layer_has_a_rank():
    layers = {layer_of(".".join(p.relative_to(ROOT.parent).with_suffix("").parts)) for p in ROOT.rglob("*.py")}
    unranked = {layer for layer in layers if rank(layer) < 0 and layer != "glsl"}
    assert not unranked, f"layers without a place in the order: {sorted(unranked)}"


def test_imports_point_down():
    upward = []
    for path in sorted(ROOT.rglob("*.py")):
        for module, target, line in imports(path):
            a, b = layer_of(module), layer_of(target)
            if b == "__version__" or a == b:
                continue
            if b == "__init__" and target != "glsph":
                continue
            if rank(b) > rank(a) or (a in ("gpu", "reference") and b in ("gpu", "reference")):
                upward.append(f"{path.relative_to(ROOT.parent)}:{line}: {module} imports {target}")
    assert not upward, "imports against the layer order:\n" + "\n".join(upward)


MAX_MODULE_LINES, MAX_FUNCTION_LINES = 400, 80


def test_modules_and_functions_read_at_once():
    """No module over 400 lines, no function over 80, unless its docstring gives the
    reason on a line starting "Long:". Mutation caught: the 903-line dump module this
    package once had, or its 205-line dump()."""
    too_long = []
    for path in sorted(ROOT.rglob("*.py")):
        text = path.read_text()
        name = path.relative_to(ROOT.parent)
        if text.count("\n") > MAX_MODULE_LINES:
            too_long.append(f"{name}: {text.count(chr(10))} lines")
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                reason = any(line.strip().startswith("Long:") for line in (ast.get_docstring(node) or "").splitlines())
                if length > MAX_FUNCTION_LINES and not reason:
                    too_long.append(f"{name}:{node.lineno} {node.name}(): {length} lines")
    assert not too_long, "too long to read at once:\n" + "\n".join(too_long)
