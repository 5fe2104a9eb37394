"""Errors that the CLI reports as one line with exit code 2 (bad input, not a bug)."""

__all__ = ["InputError", "optional_import"]


class InputError(ValueError):
    """Bad user input: the message names what is wrong, the value and what is expected."""


def optional_import(module: str, extra: str, needed_by: str = ""):
    """Import an optional dependency, or raise an InputError saying in one line which extra of
    ``pip install 'mprc[EXTRA]'`` brings it (``needed_by`` names what needs it)."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        who = f"{needed_by} needs {module}" if needed_by else f"{module} is not installed"
        raise InputError(f"{who}: pip install 'mprc[{extra}]' brings it") from None
