"""make mutate's targets (tests/mutation/targets.toml) name files that exist, and its driver refuses
bad arguments in one line (the driver itself needs the [mutate] extra only to run mutants)."""
from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DRIVER = ROOT / "tests" / "mutation" / "mutate.py"


def test_every_target_names_modules_and_tests_that_exist_with_sane_bounds():
    targets = tomllib.loads((ROOT / "tests" / "mutation" / "targets.toml").read_text())
    assert {"stl_compiler", "cfm2", "easyip", "acceptance_measurements"} <= set(targets)   # issue 28's goal
    for name, spec in targets.items():
        for path in spec["modules"] + spec["tests"]:
            assert (ROOT / path).is_file(), (name, path)
        assert all(Path(t).name.startswith("test_") for t in spec["tests"]), name
        for node in spec.get("deselect", []):                  # a test of the target's files, by name
            file, _, test = node.partition("::")
            assert file in spec["tests"] and f"def {test}(" in (ROOT / file).read_text(), (name, node)
        assert 0 < spec["timeout_s"] < spec["budget_s"] <= 3600 and spec["sample"] >= 0, name


def test_the_driver_refuses_an_unknown_target_and_a_bad_scale():
    for args, words in ((["--only", "nosuch"], "unknown target 'nosuch'"), (["--scale", "0"], "--scale")):
        r = subprocess.run([sys.executable, str(DRIVER), *args], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and words in r.stderr and r.stderr.count("\n") == 1, r.stderr


def test_only_annotations_that_are_never_evaluated_count_as_equivalent(tmp_path):
    sys.path.insert(0, str(DRIVER.parent))
    try:
        import mutate
    finally:
        sys.path.remove(str(DRIVER.parent))
    body = "def f(a: int | None, *b: str, c: bytes = b'') -> bytes | None:\n    x: int = a | 1\n    return x\n"
    lazy, eager = tmp_path / "lazy.py", tmp_path / "eager.py"
    lazy.write_text("from __future__ import annotations\n" + body)
    eager.write_text(body)
    spans = mutate._annotation_spans(lazy)
    assert mutate._annotation_spans(eager) == []           # evaluated at def time: a mutant there is live
    assert set(spans) == {((2, 9), (2, 19)), ((2, 25), (2, 28)), ((2, 33), (2, 38)), ((2, 49), (2, 61)),
                          ((3, 7), (3, 10))}
    assert not any(lo <= (3, 13) <= hi for lo, hi in spans)  # 'a | 1' is code, not an annotation
