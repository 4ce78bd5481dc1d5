"""Whole-command benchmarks (issue 23 item 4; print figures, never assert on time): what a user waits for.

Each command runs as a process, warm (caches built) and, for the step test, cold (empty compile
caches in a temporary directory: the lock-step loop and numba's functions are built again), beside
the phases of the same work in this process (imports, the lap, the lock-step loop alone, the
report) so the figures say where the time goes.
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time

import pytest

from hil.acceptance.lap_run import run_lap
from hil.report.writer import write_report
from hil.rig.virtual_rig import DEFAULT_RIG

HIL = [sys.executable, "-m", "hil.cli"]
LAP_S = 199.6       # the DR2 lap's length (frames x 10 ms)


def _wall(argv, env=None, repeat: int = 3) -> list[float]:
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = subprocess.run(argv, capture_output=True, text=True, env=env, timeout=900)
        out.append(time.perf_counter() - t0)
        assert r.returncode in (0, 1), r.stderr[-2000:]
    return out


def _fmt(walls: list[float]) -> str:
    return f"best {min(walls):.2f} s, median {statistics.median(walls):.2f} s"


def test_bench_start_up():
    for argv in (["--version"], ["lap", "--help"]):
        w = _wall(HIL + argv, repeat=5)
        print(f"\nhil {' '.join(argv)}: {_fmt(w)} (goals: --version 0.3 s, lap --help 0.5 s)")


@pytest.mark.parametrize("platform", ["2dof", "3dof"])
def test_bench_whole_lap_beside_its_phases(dr2_npz, platform, tmp_path, monkeypatch):
    cueing = platform
    for plots in ("html", "png", "none"):
        w = _wall(HIL + ["lap", "dr2", "--platform", platform, "--cueing", cueing, "--plots", plots,
                         "--report", str(tmp_path / plots)])
        print(f"\nhil lap dr2 --platform {platform} --cueing {cueing} --plots {plots}: {_fmt(w)} "
              f"= {LAP_S / statistics.median(w):.0f}x real time (goal for 3dof: 2.0 s, 100x)")
    # the same work in phases, in a fresh process for the imports
    code = ("import time; t = time.perf_counter(); import hil.acceptance.lap_run, hil.report.writer; "
            "print(time.perf_counter() - t)")
    imports = [float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True).stdout)
               for _ in range(3)]
    import hil.acceptance.lap_run as lap_run
    loops, inner = [], lap_run.run_lockstep

    def timed(*a, **k):
        t0 = time.perf_counter()
        out = inner(*a, **k)
        loops.append(time.perf_counter() - t0)
        return out
    monkeypatch.setattr(lap_run, "run_lockstep", timed)
    laps, reports = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        run, result = run_lap("dr2", cueing, platform, DEFAULT_RIG, progress=False)
        laps.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        write_report(result, run.recording, tmp_path / "phase", kind="lap", save_recording=True)
        reports.append(time.perf_counter() - t0)
    print(f"phases ({platform}): imports {statistics.median(imports):.2f} s, run_lap {statistics.median(laps):.2f} s "
          f"(of which the lock-step loop {statistics.median(loops):.2f} s), write_report with recording.npz "
          f"{statistics.median(reports):.2f} s; the whole process / the loop alone: "
          f"{statistics.median(loops) / statistics.median(w):.2f} of the loop's rate (goal 0.3)")


def test_bench_step_test_cold_and_warm(tmp_path):
    env = dict(os.environ, HIL_COMPILED_CACHE=str(tmp_path / "compiled"), NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    argv = HIL + ["step-test", "--axis", "1", "--report", str(tmp_path / "step")]
    cold = _wall(argv, env=env, repeat=1)
    warm = _wall(argv, env=env, repeat=3)
    print(f"\nhil step-test --axis 1: cold (empty compile caches) {cold[0]:.1f} s; warm {_fmt(warm)} "
          "(goals: first 15 s, later 3 s)")
