"""Tokeniser for FST STL source: words, numbers, parentheses and comparison/arithmetic symbols."""
from __future__ import annotations

import re
from dataclasses import dataclass

from .errors import StlError

_TOKEN = re.compile(r"""
    (?P<ws>[ \t\r\f]+)
  | (?P<nl>\n)
  | (?P<comment>"[^\n]*)
  | (?P<sym>>=|<=|<>|[()=<>+\-*/])
  | (?P<word>[A-Za-z0-9_.$]+)
""", re.VERBOSE)


@dataclass(frozen=True)
class Token:
    """One token with its position; ``kind`` is 'word', 'sym' or 'eof'."""

    kind: str
    text: str
    line: int
    col: int

    @property
    def upper(self) -> str:
        """The token text in upper case (keywords and operands are case-insensitive)."""
        return self.text.upper()


def tokenize(source: str, file: str = "<program>") -> list[Token]:
    """Split STL source into tokens; comments (from a double quote to end of line) are dropped."""
    tokens: list[Token] = []
    line, line_start, pos = 1, 0, 0
    while pos < len(source):
        m = _TOKEN.match(source, pos)
        if not m:
            raise StlError(f"unexpected character {source[pos]!r}", file, line, pos - line_start + 1)
        kind = m.lastgroup
        if kind == "nl":
            line, line_start = line + 1, m.end()
        elif kind in ("sym", "word"):
            tokens.append(Token(kind, m.group(), line, m.start() - line_start + 1))
        pos = m.end()
    tokens.append(Token("eof", "", line, pos - line_start + 1))
    return tokens
