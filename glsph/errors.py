"""Errors glsph raises on purpose, so callers can tell bad input from bugs."""


class GlsphError(Exception):
    """Base of every error glsph raises deliberately."""


class ParameterError(GlsphError, ValueError):
    """A parameter, scene field or particle array is out of its allowed range.

    The message always names the field and the range it must lie in.
    """


class ContextError(GlsphError, RuntimeError):
    """No usable OpenGL context: EGL missing, or a capability the pipeline needs."""


class ShaderError(GlsphError, RuntimeError):
    """A GLSL compile or link failure, with the .glsl file and line it came from."""


class GlsphWarning(UserWarning):
    """Settings that run but are likely to misbehave (dt above the stability bound)."""
