"""Errors raised while loading an FST STL program: each names file, line and column."""
from __future__ import annotations


class StlError(Exception):
    """A program that cannot be loaded; the message reads ``file:line:col: what was expected``."""

    def __init__(self, message: str, file: str = "<program>", line: int = 0, col: int = 0):
        self.file, self.line, self.col, self.reason = file, line, col, message
        super().__init__(f"{file}:{line}:{col}: {message}")
