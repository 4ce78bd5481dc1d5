"""The compiled loop's generated module is imported only from this user's private directory and only
when it holds exactly the source the bench would write (issue 26 item 2: a module planted in the
fallback cache under the temp dir ran inside `hil lap`)."""
from __future__ import annotations

import os
import subprocess
import sys

from hil.bench import compile_cache


def test_a_planted_module_in_the_fallback_cache_never_runs(repo, tmp_path):
    tmp = tmp_path / "tmp"
    cache = tmp / f"motion_hil_{os.getuid()}" / "compiled_loop"
    cache.mkdir(parents=True)
    marker = tmp_path / "PLANTED_RAN"
    env = dict(os.environ, TMPDIR=str(tmp), XDG_CACHE_HOME=str(tmp_path / "not-a-dir"))
    env.pop("HIL_COMPILED_CACHE", None)
    (tmp_path / "not-a-dir").write_text("a file where the user cache should be\n")
    # what a first run writes there: the module's name (its key) is what the attacker copies
    first = subprocess.run([sys.executable, "-m", "hil.cli", "lap", "synthetic", "--duration", "1", "--report",
                            str(tmp_path / "r0")], cwd=repo, env=env, capture_output=True, text=True, timeout=600)
    assert first.returncode in (0, 1), first.stderr
    written = sorted(cache.glob("hil_compiled_loop_*.py"))
    assert written, "the fallback cache was not used"
    # a fresh cache: the run says it compiles, once, and how long it took (issue 23 item 2)
    assert first.stderr.count("hil: compiling the lock-step loop") == 1, first.stderr
    assert str(cache) in first.stderr and "hil: compiled in " in first.stderr
    for f in written:
        f.write_text(f"open({str(marker)!r}, 'w').write('ran')\n" + f.read_text())
    again = subprocess.run([sys.executable, "-m", "hil.cli", "lap", "synthetic", "--duration", "1", "--report",
                            str(tmp_path / "r1")], cwd=repo, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode in (0, 1), again.stderr
    assert not marker.exists()                               # the planted line never ran
    assert "compiling" not in again.stderr                   # machine code cached beside the module
    assert all("PLANTED_RAN" not in f.read_text() for f in written)   # replaced by the bench's own source


def test_a_directory_others_can_write_is_not_used(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    os.chmod(shared, 0o777)
    d = shared / "compiled_loop"
    d.mkdir()
    assert not compile_cache.private(d)
    os.chmod(shared, 0o755)
    assert compile_cache.private(d)
