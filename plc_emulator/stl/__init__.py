"""The FST statement-list language: tokeniser, parser, program objects and compiler."""
from .errors import StlError
from .parser import parse_file, parse_source

__all__ = ["StlError", "parse_file", "parse_source"]
