"""The shader loader: includes, defines, #line mapping, readable errors."""
import pytest

from glsph import ShaderError
from glsph.gpu.shaders import LINE_BASE, Source, build_program


def test_expansion_exact(tmp_path):
    (tmp_path / "a.frag").write_text('#version 430 core\nfloat x;\n#include "b.glsl"\nvoid main() {}\n')
    (tmp_path / "b.glsl").write_text("float y;\n")
    src = Source("a.frag", {"FOO": 3, "BAR": True}, directory=tmp_path)
    assert src.text == ("#version 430 core\n#define BAR\n#define FOO 3\n"
                        f"#line 2 0\nfloat x;\n#line {LINE_BASE + 1} 1\nfloat y;\n#line 4 0\nvoid main() {{}}\n")
    assert src.files == ["a.frag", "b.glsl"]


def test_include_cycle_is_refused(tmp_path):
    (tmp_path / "a.frag").write_text('#version 430 core\n#include "b.glsl"\n')
    (tmp_path / "b.glsl").write_text('#include "b.glsl"\n')
    with pytest.raises(ShaderError, match="deeper than"):
        Source("a.frag", directory=tmp_path)


def test_broken_shader_names_file_and_line(ctx, tmp_path, monkeypatch):
    import glsph.gpu.shaders as shaders
    (tmp_path / "ok.vert").write_text("#version 430 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    (tmp_path / "x.frag").write_text('#version 430 core\n#include "inc.glsl"\nout vec4 c;\nvoid main() { c = vec4(f()); }\n')
    (tmp_path / "inc.glsl").write_text("float f() {\n    return 1.0;\n}\nfloat g() { return undefined_name; }\n")
    monkeypatch.setattr(shaders, "glsl_dir", lambda: tmp_path)
    with pytest.raises(ShaderError) as err:
        build_program(ctx, "ok.vert", "x.frag")
    message = str(err.value)
    assert "inc.glsl:4:" in message and "undefined_name" in message
    assert ">    4 | float g() { return undefined_name; }" in message


VARIANTS = [{}, {"sampling": "hardware"}, {"sampling": "cubic"}, {"integrator": "verlet"}, {"clamp_pressure": True},
            {"scheme": "paper"}, {"scheme": "paper", "integrator": "verlet"},
            {"surface_tension": 0.0, "viscosity": 0.0}, {"self_correction": False}, {"precision": "float16"}]


@pytest.mark.parametrize("kw", VARIANTS, ids=lambda kw: ",".join(f"{k}={v}" for k, v in kw.items()) or "default")
def test_all_pipeline_variants_compile(ctx, kw):
    """Each #define variant compiles, links and steps as the float64 oracle does.
    Budget (rel. L2 of one step's displacement and velocity change): float32
    positions near 0.5 round to 6e-8, 1.2e-4 of a step's displacement dt |v| =
    5e-4, and Verlet's velocity is (x' - x) / dt: two such ulps, 3e-4 (measured
    4e-5 to 7e-5). float16 attachments hold the fields to 1-2% (docs/accuracy.md): 3e-2.
    Mutation caught: CLAMP_PRESSURE dropped from the pipeline's defines fails the
    clamp_pressure variant (the cloud has negative pressures to clamp)."""
    import numpy as np
    import glsph
    from glsph.reference import oracle
    from tests.helpers import cloud, cloud_params, rel_l2
    x, v = cloud(np.random.default_rng(1), 200)
    kw = dict(kw)
    scheme = kw.pop("scheme", "glsph")
    params = cloud_params(n=16, **kw)
    sim = glsph.Simulation(params, x, v, scheme=scheme)
    sim.step(1)
    got = sim.read_particles()
    sim.release()
    want = oracle.step(x, v, np.ones(len(x), bool), params, scheme=scheme)
    budget = 3e-2 if params.precision == "float16" else 3e-4
    assert rel_l2(got["position"] - x, want["position"] - x) < budget
    assert rel_l2(got["velocity"] - v, want["velocity"] - v) < budget


def test_debug_mode_names_the_pass(ctx):
    import numpy as np
    import glsph
    from tests.helpers import cloud_params
    sim = glsph.Simulation(cloud_params(n=16), np.full((3, 3), 0.5), debug=True)
    sim.step(1)                       # clean: no error
    ctx.viewport = (0, 0, -1, -1)     # plant a GL error (negative viewport: GL_INVALID_VALUE)
    # the first pass of a step (the cell mask) is the one that finds it
    with pytest.raises(glsph.GlsphError, match="GL_INVALID_VALUE after the mask pass"):
        sim.step(1)
    assert ctx.error == "GL_NO_ERROR"


# ---------------------------------------------------------------- declared macros

def _macros_used(text):
    """Macro names a stage tests (#if defined / #ifdef) or uses as a value, minus
    those the text #defines itself."""
    import re
    used = set(re.findall(r"defined\s*\(?\s*([A-Z][A-Z0-9_]+)", text))
    used |= set(re.findall(r"#\s*ifn?def\s+([A-Z][A-Z0-9_]+)", text))
    own = set(re.findall(r"#\s*define\s+([A-Z][A-Z0-9_]+)", text))
    return used - own


def test_every_stage_declares_the_macros_it_reads():
    from glsph.gpu.shaders import glsl_dir
    stages = sorted(p.name for p in glsl_dir().iterdir() if p.suffix in (".vert", ".frag"))
    assert len(stages) > 10
    for name in stages:
        src = Source(name)
        missing = _macros_used(src.text) - src.declared
        assert not missing, f"{name} reads {sorted(missing)} without a '// Macros:' line declaring them"


def test_undeclared_define_is_refused_and_optional_ones_dropped(ctx, tmp_path, monkeypatch):
    import glsph.gpu.shaders as shaders
    (tmp_path / "v.vert").write_text("#version 430 core\nvoid main() { gl_Position = vec4(0.0); }\n")
    (tmp_path / "f.frag").write_text("#version 430 core\n// Macros: BRIGHT\nout vec4 c;\n"
                                     "void main() {\n#if defined(BRIGHT)\n    c = vec4(1.0);\n#else\n"
                                     "    c = vec4(0.0);\n#endif\n}\n")
    monkeypatch.setattr(shaders, "glsl_dir", lambda: tmp_path)
    with pytest.raises(ShaderError, match="no file declares the macro.* BRIHGT"):
        build_program(ctx, "v.vert", "f.frag", {"BRIHGT": True})       # a typo is caught
    # an optional define nobody declares is dropped, a declared one injected
    build_program(ctx, "v.vert", "f.frag", {"BRIGHT": True}, optional={"HAS_WALLS": True})
    assert "HAS_WALLS" not in Source("f.frag", {}).text
    assert shaders.declared_macros("v.vert", "f.frag") == {"BRIGHT"}
