"""Exceptions with one-line messages meant for users (the CLI prints them as is)."""

import errno

#: The error numbers of an output that ran out of space (a full disk, a spent quota).
NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


class SlipsimError(Exception):
    """Base class; ``exit_code`` is what the CLI exits with."""

    exit_code = 1


class ConfigError(SlipsimError, ValueError):
    """Bad input: the message names the field and what is allowed."""

    exit_code = 2


class UnrunnableConfig(ConfigError):
    """A configuration valid key by key whose derived values rule a run out (an unstable
    time step, a load that drives the junctions through the base): ``config`` is the
    validated configuration, so that ``slipsim info`` can still show those values."""

    def __init__(self, message: str, config=None):
        super().__init__(message)
        self.config = config


class SimulationBlowUp(SlipsimError, RuntimeError):
    """The integration became unphysical (non-finite value, particle left the domain, ...)."""

    exit_code = 3


class CorruptFile(ConfigError):
    """A run file that is truncated, damaged or not written by slipsim."""


class DiskFull(SlipsimError, OSError):
    """An output could not be written for lack of space (ENOSPC, EDQUOT): what was
    committed before stays readable."""

    exit_code = 3


class Checkpointed(SlipsimError):
    """A run stopped by SIGTERM or Ctrl-C after writing a checkpoint it can resume from."""

    exit_code = 75
