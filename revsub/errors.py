"""The exceptions of revsub: one base, `RevsubError`, that library and plugin users can catch.

- `revsub.lang.source.RsubError`: a problem with a model, as located diagnostics (exit status 2);
- `UsageError`: a problem with the arguments or an output path, not located in a file (2);
- `MissingDependency`: an optional dependency is not installed; the message names the extra (2);
- `EnvironmentFailure`: the environment failed a valid model (disk full, OCC refused a shape):
  the message says what failed and what to try (2);
- `InternalError`: revsub produced something it must not hand on — a bug (1).

This module imports nothing, so every layer can use it.
"""

from __future__ import annotations

#: the signals revsub unwinds like Ctrl-C (a killed job, a closed terminal, a stray signal):
#: the command line turns them into KeyboardInterrupt, so writes in progress remove their
#: temporary files, and a sweep holds them back while it records a finished variant
STOP_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2")


class RevsubError(Exception):
    """Base of every error revsub raises on purpose."""

    #: the command line's exit status for this error
    exit_status = 2


class UsageError(RevsubError):
    """A problem with the arguments or the output path (exit status 2), not located in a file."""


class MissingDependency(RevsubError):
    """An optional dependency (OCP for STEP and the plugins) is not installed."""


class EnvironmentFailure(RevsubError):
    """A valid model could not be built or written because of the environment or a library:
    a full disk, a folder that went away, OCC failing on a shape. Exit status 2."""


class InternalError(RevsubError):
    """revsub produced something it must not hand on (exit status 1): a bug."""

    exit_status = 1
