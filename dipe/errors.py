"""The base of every error that reports bad input to a user (a file, key, line or value), as
opposed to a bug. ``python -m dipe`` prints these as one line and exits with status 2.
Depends on nothing.

``CheckpointError``: a checkpoint that exists but cannot be read (truncated by a killed write,
corrupt, or not a weights-only file); its message names the file and what to do."""


class DipeInputError(ValueError):
    """Bad input: the message names the file and the key, line or value."""


class CheckpointError(DipeInputError):
    """A checkpoint file that cannot be read."""
