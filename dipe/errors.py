"""The base of every error that reports bad input to a user (a file, key, line or value), as
opposed to a bug. ``python -m dipe`` prints these as one line and exits with status 2.
Depends on nothing."""


class DipeInputError(ValueError):
    """Bad input: the message names the file and the key, line or value."""


class CheckpointError(DipeInputError):
    """A checkpoint file that cannot be read."""
