"""Nothing the bench starts listens beyond loopback unless the user asks (issue 26 item 1): the
listening TCP sockets of a running `hil campaign` (driver, scheduler, nannies, workers) and `hil tune`,
read from the kernel's socket tables for the command's whole process tree."""
from __future__ import annotations

import ipaddress
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.hil

HIL = [sys.executable, "-m", "hil.cli"]


def _tree(pid: int) -> set[int]:
    """pid and every descendant (from /proc/*/stat parent fields)."""
    parents = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            parents[int(d.name)] = int(stat.rsplit(")", 1)[1].split()[1])
    tree, grew = {pid}, True
    while grew:
        new = {p for p, pp in parents.items() if pp in tree} - tree
        tree |= new
        grew = bool(new)
    return tree


def _socket_inodes(pids) -> set[str]:
    out = set()
    for pid in pids:
        try:
            for fd in Path(f"/proc/{pid}/fd").iterdir():
                try:
                    link = os.readlink(fd)
                except OSError:
                    continue
                if link.startswith("socket:["):
                    out.add(link[8:-1])
        except OSError:
            continue
    return out


def _listening(inodes) -> list[str]:
    """Local addresses (ip:port) of the LISTEN sockets among ``inodes``, IPv4 and IPv6."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            f = line.split()
            if f[3] != "0A" or f[9] not in inodes:      # 0A: TCP_LISTEN
                continue
            hexip, hexport = f[1].split(":")
            raw = bytes.fromhex(hexip)
            raw = b"".join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))   # kernel words are little-endian
            found.append(f"{ipaddress.ip_address(raw)}:{int(hexport, 16)}")
    return found


def _listeners_while_running(argv, cwd, seconds=60.0) -> set[str]:
    proc = subprocess.Popen(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen: set[str] = set()
    try:
        end = time.monotonic() + seconds
        while time.monotonic() < end and proc.poll() is None:
            seen |= set(_listening(_socket_inodes(_tree(proc.pid))))
            if len(seen) >= 3:            # scheduler, its HTTP routes, a nanny / worker: enough seen
                time.sleep(1.0)
                seen |= set(_listening(_socket_inodes(_tree(proc.pid))))
                break
            time.sleep(0.2)
    finally:
        proc.kill()
        proc.wait(timeout=30)
        for p in _tree(proc.pid) - {proc.pid}:
            try:
                os.kill(p, 9)
            except OSError:
                pass
    return seen


def _non_loopback(addrs) -> list[str]:
    return [a for a in addrs if not ipaddress.ip_address(a.rsplit(":", 1)[0]).is_loopback]


def test_a_campaign_listens_on_loopback_only(repo, tmp_path):
    seen = _listeners_while_running(HIL + ["campaign", str(repo / "fixtures/campaigns/example.yaml"), "--out",
                                           str(tmp_path / "c"), "--workers", "1"], repo)
    assert len(seen) >= 2, seen          # the check saw the cluster at all
    assert not _non_loopback(seen), seen


def test_a_tune_listens_on_loopback_only(repo, tmp_path):
    spec = repo / "fixtures/tuning/example.yaml"        # synthetic laps: runs where the shared ones are not
    seen = _listeners_while_running(HIL + ["tune", str(spec), "--out", str(tmp_path / "t"), "--workers", "1"], repo)
    assert len(seen) >= 2, seen
    assert not _non_loopback(seen), seen
