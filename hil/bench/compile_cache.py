"""Where the compiled code lives: its directories, what they hold, and clearing them (`hil cache`,
hil.bench.cache_command).

Two kinds of files, both rebuilt on the next run when removed:

- the lock-step loop's generated modules (``hil_compiled_loop_<key>.py``, one per PLC program and
  digest of the sources it calls), in :func:`generated_dir`: ``$HIL_COMPILED_CACHE``, else
  ``$XDG_CACHE_HOME/motion_hil`` (``~/.cache/motion_hil``), else the temp directory; only a
  directory of this user's that no one else can write (the module is imported and run);
- numba's machine code (``.nbi`` index and ``.nbc`` data files) of those modules and of the
  compiled physics, control laws and PLC functions: beside each source in ``__pycache__``, or
  under ``$NUMBA_CACHE_DIR`` when that is set.

Standard library only at import time (the command's parser is built for every `hil --help`).
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from hil.numba_cache import cache_dirs

HIL = Path(__file__).resolve().parents[1]
#: the package directories whose functions numba compiles with cache=True (hil/bench: the compiled
#: loop's own time_grid and run_scans)
COMPILED_PACKAGES = (HIL / "plant", HIL / "control", HIL / "bench", HIL.parent / "plc_emulator")
#: numba's cache files: the index of a function's compiled versions and their machine code
MACHINE_CODE = ("*.nbi", "*.nbc")
GENERATED = "hil_compiled_loop_*.py"


def generated_dir() -> Path:
    """Where generated modules go: $HIL_COMPILED_CACHE, else the user cache, else the temp dir
    (created when missing; the first that is this user's and private)."""
    env = os.environ.get("HIL_COMPILED_CACHE")
    base = Path(env) if env else Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "motion_hil"
    for d in (base / "compiled_loop", Path(tempfile.gettempdir()) / f"motion_hil_{os.getuid()}" / "compiled_loop"):
        try:
            d.mkdir(parents=True, exist_ok=True, mode=0o700)
            if os.access(d, os.W_OK) and private(d):
                return d
        except OSError:
            continue
    raise OSError("no writable directory of this user's for the compiled loop's generated module")


def private(d: Path) -> bool:
    """True when ``d`` and the directory holding it are this user's and no one else can write them
    (the code imported from there runs in the bench: another user's module must never be found)."""
    for x in (d, d.parent):
        st = x.lstat()
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
            return False
    return True


def locations() -> list[tuple[str, Path, tuple[str, ...]]]:
    """(what, directory, file patterns) of every cache this project's compiled code uses."""
    gen = generated_dir()
    rows = [("generated lock-step modules", gen, (GENERATED,))]
    rows += [("their machine code", d, MACHINE_CODE) for d in cache_dirs(gen)]
    rows += [(f"machine code of {p.parent.name}/{p.name}", d, MACHINE_CODE)
             for p in COMPILED_PACKAGES for d in cache_dirs(p)]   # beside the sources and under NUMBA_CACHE_DIR
    return rows


def _files(d: Path, patterns: tuple[str, ...]) -> list[Path]:
    return sorted(f for pat in patterns for f in d.glob(pat) if f.is_file()) if d.is_dir() else []


def info() -> list[dict]:
    """One row per location: what, where, how many files, how many bytes."""
    out = []
    for what, d, patterns in locations():
        files = _files(d, patterns)
        out.append({"what": what, "dir": str(d), "files": len(files),
                    "bytes": sum(f.stat().st_size for f in files)})
    return out


def clear() -> int:
    """Remove every generated module and every machine-code file of this project's compiled code;
    returns how many files were removed. The next run compiles afresh."""
    removed = 0
    for _what, d, patterns in locations():
        for f in _files(d, patterns):
            f.unlink(missing_ok=True)
            removed += 1
    return removed
