"""Exceptions shared by the whole package.

``InputError`` and its subclasses mean "the user gave something we cannot use"; the CLI turns
them into a one-line message and exit code 2. Anything else escaping a command is a bug or a
numerical failure and exits with code 1.
"""


class HydrotoolsError(Exception):
    """Base class of every error raised on purpose by hydrotools."""


class InputError(HydrotoolsError, ValueError):
    """A value supplied by the user (argument, config entry, file) is unusable."""


class ConfigError(InputError):
    """A configuration entry is unknown or invalid.

    Parameters
    ----------
    path : str
        Dotted key path of the offending entry, e.g. ``"table.T_min"``.
    why : str
        Human-readable reason.
    """

    def __init__(self, path: str, why: str):
        self.path = path
        self.why = why
        super().__init__(f"{path}: {why}" if path else why)


class DataFileError(InputError):
    """A data file (UV background table, cooling table, snapshot) is missing or malformed."""


class ConvergenceError(HydrotoolsError, RuntimeError):
    """An iterative solver did not converge within its iteration bound."""
