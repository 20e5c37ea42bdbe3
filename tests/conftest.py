"""One GL context for the whole session (glsph.gpu.context.get_context), checked for
GL errors around every test that uses it."""
import numpy as np
import pytest

from glsph.gpu.context import get_context


@pytest.fixture(scope="session")
def ctx():
    return get_context()


@pytest.fixture(autouse=True)
def gl_error_free(request):
    if "ctx" not in request.fixturenames:
        yield
        return
    ctx = request.getfixturevalue("ctx")
    assert ctx.error == "GL_NO_ERROR", "a GL error was pending before the test"
    yield
    assert ctx.error == "GL_NO_ERROR", "the test left a GL error"


@pytest.fixture
def rng():
    return np.random.default_rng(123)
