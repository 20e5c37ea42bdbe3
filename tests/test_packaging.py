"""What `pip install .` carries: every subpackage and every shader file."""
import configparser
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_setup_cfg_lists_every_package_and_shader_kind():
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    # as setuptools itself reads the list (a comma list broken over lines reads as one name)
    from setuptools.config.setupcfg import read_configuration
    listed = set(read_configuration(ROOT / "setup.cfg")["options"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "glsph").rglob("__init__.py")}
    assert found | {"glsph.glsl"} == listed, "setup.cfg [options] packages is out of date"
    patterns = {p.strip().lstrip("*") for p in cfg["options.package_data"]["glsph.glsl"].split(",")}
    suffixes = {p.suffix for p in (ROOT / "glsl").iterdir() if p.is_file()}
    assert suffixes <= patterns, f"shader files {suffixes - patterns} would not be installed"
