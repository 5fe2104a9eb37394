"""Errors that the CLI reports as one line with exit code 2 (bad input, not a bug)."""

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad user input: the message names what is wrong, the value and what is expected."""
