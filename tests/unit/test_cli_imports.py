"""`hil --version`, `hil --help` and `hil COMMAND --help` import only the parser (issue 23 item 1).

Each case runs in a fresh interpreter (sys.modules of this test process already holds everything)
and lists the modules loaded after the command line was handled.
"""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: what building the parser must not load: each costs a tenth of a second or more to import
HEAVY = ("numpy", "numba", "scipy", "yaml", "matplotlib", "dask", "distributed", "optuna", "osqp", "control")

_PROBE = """
import contextlib, io, json, sys
from hil.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
    try:
        main({argv!r})
        code = 0
    except SystemExit as exc:
        code = exc.code
print(json.dumps({{"code": code, "out": out.getvalue(), "modules": sorted(sys.modules)}}))
"""


def _probe(argv: list[str]) -> dict:
    done = subprocess.run([sys.executable, "-c", _PROBE.format(argv=argv)], capture_output=True, text=True,
                          timeout=120, check=True)
    return json.loads(done.stdout)


def _heavy(modules: list[str]) -> list[str]:
    return sorted({m.split(".")[0] for m in modules if m.split(".")[0] in HEAVY})


def _commands() -> list[str]:
    from hil.cli import build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    return sorted(sub.choices)


def test_version_imports_nothing_heavy_and_prints_the_version():
    got = _probe(["--version"])
    assert got["code"] == 0
    assert got["out"].startswith("hil ") and got["out"].strip() != "hil"
    assert _heavy(got["modules"]) == []


@pytest.mark.parametrize("argv", [["--help"], ["lap", "--help"]], ids=["help", "lap-help"])
def test_help_imports_nothing_heavy(argv):
    got = _probe(argv)
    assert got["code"] == 0 and "usage: hil" in got["out"]
    assert _heavy(got["modules"]) == []
    # nor the simulation: the rig, the plant, the PLC's program compiler
    assert not [m for m in got["modules"] if m.startswith(("hil.rig.virtual_rig", "hil.plant", "plc_emulator.stl"))]


def test_every_command_help_imports_nothing_heavy():
    """One interpreter per command would take long; one probe per command's --help in a loop instead."""
    probe = """
import contextlib, io, json, sys
from hil.cli import main
heavy = {}
for name in %r:
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            main([name, "--help"])
        except SystemExit:
            pass
    heavy[name] = sorted({m.split(".")[0] for m in sys.modules} & set(%r))
print(json.dumps(heavy))
""" % (_commands(), HEAVY)
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, check=True)
    heavy = json.loads(done.stdout)
    assert len(heavy) >= 10            # every registered command was asked
    assert {name: mods for name, mods in heavy.items() if mods} == {}


def test_the_lazy_version_is_the_installed_one():
    from importlib import metadata
    try:
        expected = metadata.version("motion-hil-bench")
    except metadata.PackageNotFoundError:
        pytest.skip("the project is not installed (a bare checkout): hil --version says 'unknown'")
    assert _probe(["--version"])["out"].strip() == f"hil {expected}"
