"""Exceptions that the command line turns into exit code 2 with one line."""


class InputError(ValueError):
    """Bad user input: a case file, a ``--set`` value, a CLI option or a data file.

    ``field`` names the offending key (dotted, as in case files) when known.
    """

    def __init__(self, message: str, field: str | None = None):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)


class ConvergenceError(RuntimeError):
    """A numerical method did not converge; results of the last good state are kept."""
