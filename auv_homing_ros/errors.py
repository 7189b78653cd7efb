"""Errors a user can act on. The ``auv-homing`` command prints them as one line and exits 2."""


class AuvHomingError(Exception):
    """Base class of every error caused by the user's input (files, keys, values)."""


class ConfigError(AuvHomingError, ValueError):
    """A scenario, parameter or preset file is wrong; the message names the key and the problem."""


class LogFileError(AuvHomingError):
    """An MCAP log cannot be read or written as asked; the message names the file and the problem."""
