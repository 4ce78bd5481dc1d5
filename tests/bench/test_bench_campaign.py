"""Campaign benchmark (prints figures; never asserts on time): throughput of an 8-cell campaign of
short `hil lap` runs with 1 worker and with 2, and the campaign's own overhead (cluster start and
stop, scheduling, the database) against the runs' summed wall time."""
from __future__ import annotations

import io
import json
import statistics

import pytest

from hil.campaign.cell import report_dir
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
        loops = [json.loads((report_dir(out, c.id) / "report.json").read_text())["metadata"]["loop_wall_s"]
                 for c in campaign.cells]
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
        cell = sum(walls)
        print(f"  cell overhead (issue 23): summed cell wall {cell:.1f} s, of which the lock-step runs "
              f"{sum(loops):.1f} s; wall less loop = {100 * (cell - sum(loops)) / cell:.0f} % of the summed cell "
              "time (goal under 20 %)")
    (r1, _), (r2, _) = figures[1], figures[2]
    print(f"throughput 2 workers / 1 worker: {r1.wall_s / r2.wall_s:.2f}x (2 cores shared with other work; "
          f"ideal 2.00x); summed run time 1 worker {r1.run_wall_s:.1f} s, 2 workers {r2.run_wall_s:.1f} s "
          f"(> 1 worker's: the two workers compete for the cores)")


@pytest.mark.slow
def test_bench_example_campaign_cell_overhead(tmp_path):
    """Issue 23's figure: the shipped 8-cell example on 2 workers, each cell's wall against its own
    lock-step run's (report.json metadata ``loop_wall_s``); the first cell in each worker loads the
    compiled loop."""
    import hil_fixtures
    campaign = load_campaign(hil_fixtures.campaign("example"))
    res = run_campaign(campaign, tmp_path / "out", workers=2, stream=io.StringIO())
    assert res.recorded == len(campaign.cells) == 8
    with Store(tmp_path / "out") as store:
        rows = store.rows()
    walls = {cid: r["wall_s"] for cid, r in rows.items()}
    loops = {c.id: json.loads((report_dir(tmp_path / "out", c.id) / "report.json").read_text())["metadata"][
        "loop_wall_s"] for c in campaign.cells}
    cell, loop = sum(walls.values()), sum(loops.values())
    print(f"\nexample campaign, 8 cells, 2 workers: {res.wall_s:.1f} s wall; summed cell wall {cell:.1f} s, of which "
          f"the lock-step runs {loop:.1f} s: wall less loop {100 * (cell - loop) / cell:.0f} % of the summed cell "
          f"time (goal under 20 %); per cell: " + ", ".join(f"{walls[c]:.2f}/{loops[c]:.2f} s" for c in walls))
