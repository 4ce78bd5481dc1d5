"""The bounds of a tuning's trial budget: the file's `trials` and `hil tune --trials` (standard
library only: the command's parser reads them for its --help)."""
from __future__ import annotations

MAX_TRIALS = 10_000
DEFAULT_TRIALS = 32
