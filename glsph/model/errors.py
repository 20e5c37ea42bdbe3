"""Errors glsph raises on purpose, so callers can tell bad input from bugs."""


class GlsphError(Exception):
    """Base of every error glsph raises deliberately."""


class ParameterError(GlsphError, ValueError):
    """A parameter, scene field or particle array is out of its allowed range.

    The message always names the field and the range it must lie in; `key`
    (when known) is the field, so a scene loader can add the file and line.
    """

    def __init__(self, message, key=None):
        super().__init__(message)
        self.key = key


class ResourceError(ParameterError):
    """A run that would not fit the context's limits or the memory allowed;
    the message gives the estimate and the limit."""


class CheckpointError(GlsphError, ValueError):
    """A checkpoint file that is truncated, corrupted or not glsph's."""


class OutputError(GlsphError):
    """An output file could not be written (folder full, read-only, gone)."""


class ContextError(GlsphError, RuntimeError):
    """No usable OpenGL context: EGL missing, or a capability the pipeline needs."""


class ShaderError(GlsphError, RuntimeError):
    """A GLSL compile or link failure, with the .glsl file and line it came from."""


class GlsphWarning(UserWarning):
    """Settings that run but are likely to misbehave (dt above the stability bound)."""
