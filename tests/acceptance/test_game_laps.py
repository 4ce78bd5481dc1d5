"""Games' telemetry through the whole bench (issue 27): `hil capture` as a process records datagrams sent
on loopback, and `hil lap` / `hil fidelity` run on the capture; `hil lap --game` reads a file of F1
packets back to back. The datagrams are built from each format's layout (tests/unit/telemetry/
test_game_readers.py): a 16 s drive: accelerating, a left turn, braking downhill, a banked road."""
from __future__ import annotations

import json
import re
import socket
import subprocess
import sys
import time

import pytest

from game_datagrams import BUILDERS, RATE_HZ, AssettoCorsaGame

pytestmark = pytest.mark.hil

HIL = [sys.executable, "-m", "hil.cli"]


def drive(game: str) -> list[tuple[float, bytes]]:
    """16 s: 4 s accelerating, 4 s turning left, 4 s braking downhill, 4 s on a banked road."""
    return BUILDERS[game](("accelerate", "left", "brake-downhill", "bank"))


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _send(port: int, recs) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        t0 = time.monotonic()
        for k, (_, data) in enumerate(recs):      # at 4x the game's rate: 16 s of driving in 4 s
            tx.sendto(data, ("127.0.0.1", port))
            time.sleep(max(0.0, t0 + k / (4 * RATE_HZ) - time.monotonic()))


@pytest.mark.parametrize("game", ["f1", "beamng", "ac", "forza"])
def test_hil_capture_then_hil_lap_and_fidelity_on_the_capture(game, repo, tmp_path):
    """Assetto Corsa sends only to a client that asks: a game on loopback (tests/game_datagrams.py)
    answers hil capture's handshake and streams to it; the others are sent to the port it listens on."""
    recs = drive(game)
    ac = AssettoCorsaGame(recs, 1 / (4 * RATE_HZ)) if game == "ac" else None
    port, out = (ac.port if ac else _free_port()), tmp_path / f"{game}.hilcap"
    if ac:
        ac.start()
    cap = subprocess.Popen(HIL + ["capture", "--game", game, "--port", str(port), "--seconds", "10", "--out",
                                  str(out)], cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert ("asking ac" if ac else "listening") in cap.stdout.readline()
    if not ac:
        _send(port, recs)
    stdout, stderr = cap.communicate(timeout=60)
    assert cap.returncode == 0, stderr
    assert f"{len(recs)} datagrams" in stdout, stdout
    if ac:
        ac.join(10)
        assert ac.ops == [0, 1, 3]                # handshake, subscribe, dismiss
    from hil.telemetry.laps import load_lap
    counts = load_lap(out).counts
    assert counts["rejected"] == 0 and counts["resets"] == 0 and counts["teleports"] == 0, counts
    r = subprocess.run(HIL + ["lap", str(out), "--platform", "3dof", "--cueing", "3dof", "--load", "empty",
                              "--report", str(tmp_path / "lap"), "--json-only"],
                       cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    rep = json.loads((tmp_path / "lap" / "report.json").read_text())
    m = {x["name"]: x for x in rep["measurements"]}
    # F1 and Forza packets carry the game's time (16 s of driving); BeamNG's and AC's are timed by their
    # arrival: the lap lasts as long as the datagrams took to arrive (4 s)
    assert m["frames.sent"]["value"] > (1500 if game in ("f1", "forza") else 400), m["frames.sent"]
    assert m["a1.fault_events"]["value"] == 0
    f = subprocess.run(HIL + ["fidelity", str(out), "--platforms", "3dof", "--report", str(tmp_path / "fid")], cwd=repo,
                       capture_output=True, text=True, timeout=300)
    assert f.returncode == 0, f.stderr[-2000:]


def test_hil_lap_reads_a_file_of_f1_packets_back_to_back_with_game(repo, tmp_path):
    raw = tmp_path / "f1.bin"
    raw.write_bytes(b"".join(d for _, d in drive("f1")))
    r = subprocess.run(HIL + ["lap", str(raw), "--game", "f1", "--platform", "3dof", "--cueing", "3dof", "--load",
                              "empty", "--report", str(tmp_path / "lap"), "--json-only"],
                       cwd=repo, capture_output=True, text=True, timeout=300)
    assert r.returncode in (0, 1), r.stderr[-2000:]
    assert (tmp_path / "lap" / "report.json").exists()
    bad = subprocess.run(HIL + ["lap", str(raw), "--game", "rfactor", "--report", str(tmp_path / "x")], cwd=repo,
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and re.search(r"game 'rfactor': not one the bench reads", bad.stderr), bad.stderr
    assert "Traceback" not in bad.stderr


def test_hil_cue_reads_f1_live_over_loopback_with_game(repo, tmp_path):
    port, out = _free_port(), tmp_path / "cue.csv"
    cue = subprocess.Popen(HIL + ["cue", f"udp:{port}:6", "--game", "f1", "--cueing", "3dof", "--out", str(out)],
                           cwd=repo, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "listening for f1 telemetry" in cue.stderr.readline()       # said once the socket is bound
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:
        for _, data in drive("f1")[:960]:   # the first 8 s of the drive (motion and lap data), in about 1 s
            tx.sendto(data, ("127.0.0.1", port))
            time.sleep(0.001)
    stdout, stderr = cue.communicate(timeout=60)
    assert cue.returncode == 0, stderr
    rows = out.read_text().splitlines()
    assert len(rows) > 700, len(rows)        # 8 s of the game's time on the 10 ms grid
