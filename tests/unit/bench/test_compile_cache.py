"""`hil cache info|clear` and the compile notice's test of numba's cache (issue 23 item 2)."""
from __future__ import annotations

import importlib.util
import sys

import pytest

from hil import numba_cache
from hil.bench import compile_cache, compiled_loop
from hil.cli import main


@pytest.fixture
def caches(tmp_path, monkeypatch):
    """Both cache roots and stand-ins of the compiled packages in tmp_path (the real ones' caches are
    left alone), each location holding a machine-code file and a bystander."""
    monkeypatch.setenv("HIL_COMPILED_CACHE", str(tmp_path / "gen"))
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setattr(compile_cache, "COMPILED_PACKAGES",
                        tuple(tmp_path / "src" / p.parent.name / p.name for p in compile_cache.COMPILED_PACKAGES))
    for _what, d, patterns in compile_cache.locations():
        d.mkdir(parents=True, exist_ok=True)
        for pat in patterns:
            (d / pat.replace("*", "x")).write_bytes(b"0123456789")
        (d / "README.txt").write_text("not ours\n")
    return tmp_path


def test_info_lists_every_location_under_the_configured_roots(caches, capsys):
    rows = compile_cache.info()
    dirs = [r["dir"] for r in rows]
    assert dirs[0] == str(caches / "gen" / "compiled_loop")
    assert all(d.startswith((str(caches / "gen"), str(caches / "numba"), str(caches / "src"))) for d in dirs)
    # the generated modules; their machine code and the four compiled packages', each beside the
    # sources (__pycache__) and under NUMBA_CACHE_DIR
    assert len(rows) == 1 + 2 + 4 * 2 and len(set(dirs)) == len(rows)
    assert [r["files"] for r in rows] == [1] + [2] * 10       # the bystanders are not counted
    assert sum(r["bytes"] for r in rows) == 21 * 10
    assert main(["cache", "info"]) == 0
    out = capsys.readouterr().out
    assert "total" in out and " 21 files" in out and str(caches / "numba") in out


def test_clear_removes_only_the_compiled_files(caches, capsys):
    assert main(["cache", "clear"]) == 0
    assert "removed 21 files" in capsys.readouterr().out
    assert all(r["files"] == 0 for r in compile_cache.info())
    assert all((d / "README.txt").is_file() for _w, d, _p in compile_cache.locations())
    assert compile_cache.clear() == 0                         # nothing left to remove


def test_without_numba_cache_dir_the_machine_code_is_beside_the_sources(monkeypatch, tmp_path):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("HIL_COMPILED_CACHE", str(tmp_path))
    rows = compile_cache.locations()
    assert rows[1][1] == tmp_path / "compiled_loop" / "__pycache__"
    assert rows[2][1] == compile_cache.HIL / "plant" / "__pycache__"


def test_an_unknown_action_is_a_one_line_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["cache", "wipe"])
    assert exc.value.code == 2 and "invalid choice: 'wipe'" in capsys.readouterr().err


def _tiny_module(d):
    src = d / "tiny_loop.py"
    src.write_text("from numba import njit\n\n@njit(cache=True)\ndef run_scans(x):\n    return x + 1\n")
    spec = importlib.util.spec_from_file_location("tiny_loop", src)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["tiny_loop"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_compile_pending_follows_numbas_own_index(tmp_path):
    mod = _tiny_module(tmp_path)
    try:
        assert compiled_loop.compile_pending(mod)              # nothing compiled yet
        assert mod.run_scans(1) == 2                           # compiles and writes the cache
        assert not compiled_loop.compile_pending(mod)
        index = {*tmp_path.rglob("tiny_loop.run_scans-*.nbi"),
                 *numba_cache.machine_code_dir(tmp_path).glob("tiny_loop.run_scans-*.nbi")}
        assert index
        for f in index:
            f.unlink()
        assert compiled_loop.compile_pending(mod)              # the index gone: the next process compiles
    finally:
        sys.modules.pop("tiny_loop", None)


def test_compile_pending_without_numbas_cache_says_no():
    class NotNumba:
        run_scans = staticmethod(lambda x: x)
    assert compiled_loop.compile_pending(NotNumba) is False


def test_cache_build_runs_each_command_as_a_process_and_says_what_it_did(monkeypatch, capsys):
    import io
    from hil.bench import cache_command
    monkeypatch.setattr(cache_command, "BUILD", (("lap", "synthetic", "--duration", "0.5"),))
    out = io.StringIO()
    took = cache_command.build(out)
    line = out.getvalue().strip()
    assert line.startswith("hil lap synthetic --duration 0.5: ") and line.split(": ")[1].split(",")[0] in (
        "compiled", "loaded") and took > 0
    monkeypatch.setattr(cache_command, "BUILD", (("lap", "no-such-lap"),))
    with pytest.raises(OSError, match="hil lap no-such-lap exited 2: .*no-such-lap"):
        cache_command.build(io.StringIO())
