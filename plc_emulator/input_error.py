"""The one base of every bad-input error: a file, an option or a value the user gave.

A command prints an InputError's message on one line and exits 2; any other exception is a bug
and keeps its traceback. It is a ValueError, so code that validates values keeps reading as such.
"""
from __future__ import annotations


class InputError(ValueError):
    """Bad input; the message names the file (and line, key) or the option, and what is allowed."""


class FileKeyError(InputError):
    """A config file's bad key: ``FileKeyError(path, key, message)`` reads "path: key 'k': message".
    Given one argument, that is the whole message (a file that cannot be read as YAML: the
    reader's line already names the file and line:column)."""

    def __init__(self, path, key: str | None = None, message: str | None = None):
        super().__init__(str(path) if key is None else f"{path}: key {key!r}: {message}")
