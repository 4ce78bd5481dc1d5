"""Small helpers shared by every command and config loader: port arguments, YAML error positions."""
from __future__ import annotations

import argparse


def port_arg(text: str) -> int:
    """argparse type: a UDP port 0..65535 (0 lets the OS pick a free one)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"port {v} outside 0..65535")
    return v


def duration_arg(text: str) -> float:
    """argparse type: a duration > 0 s; 'inf' runs until stopped; NaN is refused."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
    if not v > 0:        # also false for NaN
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0 s (or inf)")
    return v


def yaml_error(file: str, exc) -> str:
    """One line for a YAML syntax error: ``file:line:col: not valid YAML (problem)``."""
    mark = getattr(exc, "problem_mark", None)
    where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
    return f"{file}{where}: not valid YAML ({getattr(exc, 'problem', None) or 'syntax'})"
