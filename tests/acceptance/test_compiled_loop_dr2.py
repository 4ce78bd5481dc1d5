"""The DR2 lap on the compiled lock-step loop gives the interpreted loop's recording bit for bit
(issue 10 item 3): every channel, the measurements and the frame counts, 2-DOF (appendix_c.awl)
and 3-DOF (three_axis.awl, the driver load), with wire faults on the 3-DOF run."""
from __future__ import annotations

import numpy as np
import pytest

from hil.acceptance.lap_run import run_lap
from hil.bench.lockstep import RunFaults
from hil.bench.loop_select import select_loop
from hil.bench.wire import WireFaults
from hil.rig.virtual_rig import DEFAULT_RIG

pytestmark = pytest.mark.hil


@pytest.fixture
def loop_default():
    """Restore the process default loop after a test that changes it."""
    yield select_loop
    select_loop("compiled")


@pytest.mark.parametrize("platform,faults,control", [
    ("2dof", RunFaults(), "cmax"),
    ("3dof", RunFaults(WireFaults(loss=0.02, reorder=0.02, seed=11), supply_drop_at_s=150.0), "cmax"),
    ("3dof", RunFaults(), "platform"),
])
def test_dr2_lap_compiled_is_the_interpreted_lap_bit_for_bit(dr2_npz, loop_default, platform, faults, control):
    runs = {}
    for loop in ("compiled", "interpreted"):
        loop_default(loop)
        runs[loop] = run_lap(str(dr2_npz), "3dof" if control == "platform" else None, platform, DEFAULT_RIG,
                             faults=faults, progress=False, control=control)
        assert runs[loop][0].metadata["loop"] == loop
    (a, ra), (b, rb) = runs["compiled"], runs["interpreted"]
    assert a.recording.channels == b.recording.channels and len(a.recording) == len(b.recording) > 90_000
    for ch in a.recording.channels:
        assert np.array_equal(a.recording[ch], b.recording[ch], equal_nan=True), ch
    assert ra.to_dict()["measurements"] == rb.to_dict()["measurements"]
    assert ra.outcome == rb.outcome and a.counts == b.counts
