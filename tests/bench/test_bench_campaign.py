"""Campaign benchmark (prints figures; never asserts on time): throughput of an 8-cell campaign of
short `hil lap` runs with 1 worker and with 2, and the campaign's own overhead (cluster start and
stop, scheduling, the database) against the runs' summed wall time."""
from __future__ import annotations

import io
import statistics

import pytest

from hil.campaign.driver import run_campaign
from hil.campaign.spec import load_campaign
from hil.campaign.store import Store

CAMPAIGN = """\
name: bench
kind: lap
laps: [{lap: synthetic, duration: 6}, {lap: synthetic, duration: 8}]
cueing: [2dof, appendix-d]
loads: [empty, driver]
"""


@pytest.mark.slow
def test_bench_campaign_throughput_1_vs_2_workers(tmp_path):
    f = tmp_path / "bench.yaml"
    f.write_text(CAMPAIGN)
    campaign = load_campaign(f)
    figures = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        res = run_campaign(campaign, out, workers=workers, stream=io.StringIO())
        with Store(out) as store:
            walls = [r["wall_s"] for r in store.rows().values()]
        assert res.recorded == len(campaign.cells) == 8
        figures[workers] = (res, walls)
        rate = res.recorded / res.wall_s * 60
        overhead = res.wall_s - res.run_wall_s / workers
        print(f"\ncampaign of {res.recorded} lap cells on {workers} worker(s): {res.wall_s:.1f} s wall, "
              f"{rate:.1f} runs/min; runs {res.run_wall_s:.1f} s summed (median {statistics.median(walls):.2f} s, "
              f"first-in-worker max {max(walls):.2f} s); overhead: wall - summed/workers = {overhead:.1f} s "
              f"({100 * overhead / res.run_wall_s:.1f}% of the summed run time, the issue's measure; "
              f"{100 * overhead / res.wall_s:.0f}% of the wall time), of which cluster start "
              f"{res.cluster_start_s:.1f} s and stop {res.cluster_stop_s:.1f} s")
    (r1, _), (r2, _) = figures[1], figures[2]
    print(f"throughput 2 workers / 1 worker: {r1.wall_s / r2.wall_s:.2f}x (2 cores shared with other work; "
          f"ideal 2.00x); summed run time 1 worker {r1.run_wall_s:.1f} s, 2 workers {r2.run_wall_s:.1f} s "
          f"(> 1 worker's: the two workers compete for the cores)")
