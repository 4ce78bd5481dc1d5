"""The collector is paused inside a lock-step run and restored as it was, also on an error."""
from __future__ import annotations

import gc

import pytest

from hil.bench.gc_pause import gc_paused


@pytest.mark.parametrize("enabled", [True, False])
def test_the_collector_is_restored_as_it_was(enabled):
    was = gc.isenabled()
    try:
        (gc.enable if enabled else gc.disable)()
        with gc_paused():
            assert not gc.isenabled()
        assert gc.isenabled() is enabled
        with pytest.raises(RuntimeError):
            with gc_paused():
                raise RuntimeError("a run that fails")
        assert gc.isenabled() is enabled
    finally:
        (gc.enable if was else gc.disable)()


def test_a_lockstep_run_pauses_it(monkeypatch):
    from hil.acceptance.lap_run import run_lap
    from hil.rig.virtual_rig import DEFAULT_RIG
    import hil.bench.lockstep as lockstep
    seen = []
    inner = lockstep.start_up
    monkeypatch.setattr(lockstep, "start_up", lambda *a, **k: seen.append(gc.isenabled()) or inner(*a, **k))
    assert gc.isenabled()
    run_lap("synthetic", None, "2dof", DEFAULT_RIG, duration_s=0.5, progress=False)
    assert seen == [False] and gc.isenabled()
