"""Keep numba's on-disk cache of this package honest.

numba's cache (``@njit(cache=True)``) checks only the file a compiled function is defined in: an
edit to a function it calls in another file (hil.control.platform_law for
hil.control.cycle.advance_platform, say, or the physics of hil.plant for every control cycle)
leaves the old machine code in use. So a digest of every source the compiled functions of
hil.plant and hil.control take in is kept beside each package's cache; when it differs, the
package's cache files are removed before anything is compiled, and the next call compiles afresh.
Runs once, from hil/plant/__init__.py (hil.control imports hil.plant, so it runs first). A
directory that cannot be written is left alone (an installed package is not edited).
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

HIL = Path(__file__).resolve().parent
#: the packages whose functions numba compiles with cache=True: the physics and the control laws
PACKAGES = (HIL / "plant", HIL / "control")
#: sources those compiled functions take in: both packages (control calls the physics of plant)
SOURCES = PACKAGES
STAMP = "numba_sources.sha256"


def digest(sources=SOURCES) -> str:
    """SHA-256 over the bytes of every .py file of ``sources`` (files or directories), in path order."""
    h = hashlib.sha256()
    files = sorted(f for s in map(Path, sources) for f in ([s] if s.is_file() else s.glob("*.py")))
    for f in files:
        h.update(f.name.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def machine_code_dir(source_dir: Path) -> Path:
    """Where numba keeps the machine code of functions defined in ``source_dir``'s files: under
    $NUMBA_CACHE_DIR when that is set (numba's own naming of the subdirectory), else __pycache__."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        from numba.core.caching import UserProvidedCacheLocator
        sub = UserProvidedCacheLocator.get_suitable_cache_subpath(str(source_dir / "__init__.py"))
        return Path(os.environ["NUMBA_CACHE_DIR"]) / sub
    return source_dir / "__pycache__"


def cache_dirs(pkg: Path) -> list[Path]:
    """Every directory numba may have kept ``pkg``'s machine code in: the package's __pycache__,
    and the one under $NUMBA_CACHE_DIR when that is set (a cache moved there is refreshed too)."""
    return list(dict.fromkeys([pkg / "__pycache__", machine_code_dir(pkg)]))


def refresh_all(packages=PACKAGES, sources=SOURCES) -> int:
    """Refresh every cache of every compiled package (see refresh); returns how many files were removed."""
    return sum(refresh(d, sources) for pkg in packages for d in cache_dirs(pkg))


def refresh(cache_dir: Path, sources=SOURCES) -> int:
    """Remove the numba cache files in ``cache_dir`` if the sources changed since the last stamp;
    returns how many were removed."""
    try:
        now = digest(sources)
        stamp = cache_dir / STAMP
        if stamp.is_file() and stamp.read_text().strip() == now:
            return 0
        removed = 0
        for f in [*cache_dir.glob("*.nbi"), *cache_dir.glob("*.nbc")] if cache_dir.is_dir() else []:
            f.unlink(missing_ok=True)
            removed += 1
        cache_dir.mkdir(exist_ok=True)
        stamp.write_text(now + "\n")
        return removed
    except OSError:
        return 0
