"""Exceptions and warnings of creepgroan.

Every user-facing failure is a :class:`CreepgroanError` carrying *where* (a
file, a ``section.key``, an option) and *what* is wrong and what is allowed.
The CLI prints it as one line ``error: <where>: <what>`` and exits with code 2.
"""

from __future__ import annotations


class CreepgroanError(Exception):
    """A user-facing error: bad input, a solver failure, an unreadable file.

    Parameters
    ----------
    where : str
        Where the problem is: a file path, ``section.key``, an option name.
    what : str
        What is wrong and what is allowed.
    """

    def __init__(self, where: str, what: str) -> None:
        super().__init__(f"{where}: {what}")
        self.where = where
        self.what = what

    def within(self, prefix: str) -> CreepgroanError:
        """Return the same error located inside ``prefix`` (e.g. a file name)."""
        return type(self)(f"{prefix}: {self.where}" if self.where else prefix, self.what)


class ParameterError(CreepgroanError, ValueError):
    """A parameter value is invalid (non-finite, out of range, wrong shape)."""


class SolverError(CreepgroanError, RuntimeError):
    """The integrator failed: step-size underflow, non-finite state, step budget."""


class SuspiciousParameterWarning(UserWarning):
    """A legal but probably mistaken parameter combination (e.g. mu_s < mu_d)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived while a command ran (raised in the main thread, like Ctrl-C).

    A ``KeyboardInterrupt``, so every clean-up path of an interrupt runs; the CLI
    ends with exit code 143 (128 + SIGTERM) instead of 130.
    """


class WorkLost(CreepgroanError, RuntimeError):
    """Parallel work could not finish: a worker process or the scheduler went away.

    What was finished is kept (map checkpoints); the message says how to continue.
    """


class DataWarning(SuspiciousParameterWarning):
    """Input data or saved state looks damaged or unsuitable (a truncated file, a bad
    checkpoint, a sample rate too low for the model's frequencies); the result may be
    incomplete or aliased."""
