"""The base of every error daf raises for a user's mistake (bad input, bad config).

The ``daf`` command prints such errors as one line, without a traceback.
"""


class DafError(ValueError):
    """A user-facing error with a one-line message naming what is wrong and what is allowed."""


def is_user_error(exc: BaseException) -> bool:
    """Errors daf defines for bad input: DafError, or any ValueError subclass of daf's own."""
    cls = type(exc)
    return isinstance(exc, DafError) or (
        isinstance(exc, ValueError) and cls.__module__.startswith("daf.")
    )
