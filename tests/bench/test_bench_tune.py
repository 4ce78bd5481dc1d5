"""Tuning benchmark (prints figures; never asserts on time): trials per minute of the example
study (fixtures/tuning/example.yaml: 2-DOF washout, 40 s synthetic lap + braking step per trial)
on 1 worker and on 2, and the session's own overhead (cluster start, the study's database)."""
from __future__ import annotations

import io

import pytest

import hil_fixtures
from hil.tuning.driver import run_tune
from hil.tuning.spec import load_tune


@pytest.mark.slow
def test_bench_tune_trials_per_minute_1_vs_2_workers(tmp_path):
    spec = load_tune(hil_fixtures.path("tuning", "example.yaml"))
    figures = {}
    for workers in (1, 2):
        res = run_tune(spec, tmp_path / f"w{workers}", workers=workers, stream=io.StringIO())
        assert res.ran == spec.trials
        figures[workers] = res
        loop_s = res.wall_s - res.cluster_start_s
        print(f"\ntune {spec.name}: {res.ran} trials on {workers} worker(s): {res.wall_s:.1f} s wall, "
              f"{60 * res.ran / res.wall_s:.0f} trials/min ({60 * res.ran / loop_s:.0f} without the "
              f"{res.cluster_start_s:.1f} s "
              f"cluster start); evaluations {res.eval_wall_s:.1f} s summed ({res.eval_wall_s / res.ran:.2f} s each)")
    r1, r2 = figures[1], figures[2]
    print(f"throughput 2 workers / 1 worker: {r1.wall_s / r2.wall_s:.2f}x (2 cores shared with other work; "
          f"batches of {spec.batch} trials)")
