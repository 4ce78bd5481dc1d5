"""`make mutate`: mutation testing of the modules a verdict rests on, bounded in time.

Why cosmic-ray (and not mutmut): it mutates the source file on disk and runs the test command in
a fresh process per mutant, so the numba-compiled functions (plc_emulator/compiled_functions.py,
whose source numba compiles) are mutated like any other code; mutmut 3 dispatches every function
through an in-process trampoline that numba cannot compile. Its sessions are SQLite, so a run
cut by its budget keeps what it did.

For each target of tests/mutation/targets.toml (modules, the tests that judge them, a sample size,
a wall-clock budget):
1. a copy of the project under build/mutate/<target>/tree: cosmic-ray changes files in place,
   and the checkout is never touched (a copy cut mid-mutant is thrown away, not restored);
2. a cosmic-ray session there; the mutants inside annotations are marked equivalent (every module
   here imports ``annotations`` from __future__, so an annotation is never evaluated); a seeded
   random sample of the others is kept, the rest marked skipped; the unmutated tests must pass
   first (baseline);
3. ``cosmic-ray exec`` until done or the budget is spent;
4. per target: killed, survived, incompetent, timed out and not run, the mutation score
   killed / (killed + survived), and every survivor's file, line and operator, in
   build/mutate/report.md and report.json.

Usage: python tests/mutation/mutate.py [--jobs N] [--only NAME ...] [--scale F] [--seed S]
(``--scale`` multiplies every sample and budget: 0.25 for a quick look).
"""
from __future__ import annotations

import argparse
import ast
import json
import os
import random
import shlex
import shutil
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "mutate"
TARGETS = Path(__file__).with_name("targets.toml")
#: what a tree copy needs to import the project and run its tests
COPY = ("plc_emulator", "hil", "hil_fixtures", "fixtures", "tests", "pyproject.toml")


def _copy_tree(dst: Path) -> None:
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", "build")
    for name in COPY:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dst / name, ignore=ignore, symlinks=True)
        elif src.exists():
            shutil.copy2(src, dst / name)


def _env(target_dir: Path, tree: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1",
               NUMBA_CACHE_DIR=str(target_dir / "numba_cache"),
               HIL_COMPILED_CACHE=str(target_dir / "compiled_cache"), HYPOTHESIS_PROFILE="ci")
    env.pop("PYTEST_ADDOPTS", None)
    return env


def _config(tree: Path, spec: dict) -> str:
    tests = " ".join(spec["tests"] + [f"--deselect {shlex.quote(d)}" for d in spec.get("deselect", [])])
    command = f"{sys.executable} -m pytest -x -q -p no:cacheprovider -p no:randomly {tests}"
    mods = ", ".join(json.dumps(m) for m in spec["modules"])
    return (f"[cosmic-ray]\nmodule-path = [{mods}]\ntimeout = {float(spec['timeout_s'])}\n"
            f"excluded-modules = []\ntest-command = {json.dumps(command)}\n\n"
            "[cosmic-ray.distributor]\nname = \"local\"\n")


EQUIVALENT = "equivalent: inside an annotation of a module with 'from __future__ import annotations'"
SAMPLED_OUT = "not in the sample"


def _annotation_spans(path: Path) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """(start, end) positions of every annotation of a module whose annotations are never evaluated
    (it imports ``annotations`` from __future__); none otherwise."""
    tree = ast.parse(path.read_text())
    lazy = any(isinstance(n, ast.ImportFrom) and n.module == "__future__" and
               any(a.name == "annotations" for a in n.names) for n in tree.body)
    if not lazy:
        return []
    notes = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            notes += [x.annotation for x in (*a.posonlyargs, *a.args, *a.kwonlyargs, a.vararg, a.kwarg)
                      if x is not None and x.annotation is not None]
            notes += [node.returns] if node.returns is not None else []
        elif isinstance(node, ast.AnnAssign):
            notes.append(node.annotation)
    return [((n.lineno, n.col_offset), (n.end_lineno, n.end_col_offset)) for n in notes]


def _sample(session: Path, tree: Path, n: int, seed: int) -> tuple[int, int]:
    """Mark the mutants inside annotations equivalent, then keep a seeded random sample of n of the
    others (0: all) and mark the rest skipped. Returns (all mutants, equivalent ones)."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import WorkerOutcome, WorkResult
    spans: dict[str, list] = {}
    with use_db(str(session), WorkDB.Mode.open) as db:
        # in source order (job ids are random: sorted by them, every run would sample other mutants)
        items = sorted(db.work_items, key=lambda w: (str(w.mutations[0].module_path), tuple(w.mutations[0].start_pos),
                                                     tuple(w.mutations[0].end_pos), w.mutations[0].operator_name,
                                                     w.mutations[0].occurrence))
        equivalent = []
        for item in items:
            m = item.mutations[0]
            where = spans.setdefault(str(m.module_path), _annotation_spans(tree / m.module_path))
            if any(lo <= tuple(m.start_pos) and tuple(m.end_pos) <= hi for lo, hi in where):
                equivalent.append(item.job_id)
        if equivalent:
            db.set_multiple_results(equivalent, WorkResult(worker_outcome=WorkerOutcome.SKIPPED, output=EQUIVALENT))
        live = [w.job_id for w in items if w.job_id not in set(equivalent)]
        if n and n < len(live):
            keep = set(random.Random(seed).sample(live, n))
            db.set_multiple_results([i for i in live if i not in keep],
                                    WorkResult(worker_outcome=WorkerOutcome.SKIPPED, output=SAMPLED_OUT))
        return len(items), len(equivalent)


def _results(session: Path) -> tuple[dict, list]:
    from cosmic_ray.work_db import WorkDB, use_db
    counts = {"killed": 0, "survived": 0, "incompetent": 0, "timed_out": 0, "not_run": 0, "skipped": 0,
              "equivalent": 0}
    survivors = []
    with use_db(str(session), WorkDB.Mode.open) as db:
        items = {item.job_id: item for item in db.work_items}
        done = dict(db.results)
    for job, item in items.items():
        res = done.get(job)
        if res is None:
            counts["not_run"] += 1
            continue
        if res.worker_outcome == "skipped":
            counts["equivalent" if res.output == EQUIVALENT else "skipped"] += 1
        elif res.test_outcome == "killed":
            counts["timed_out" if res.output == "timeout" else "killed"] += 1   # cosmic-ray says exactly that
        elif res.test_outcome == "survived":
            counts["survived"] += 1
            m = item.mutations[0]
            survivors.append({"file": str(m.module_path), "line": m.start_pos[0], "operator": m.operator_name,
                              "diff": [x for x in (res.diff or "").splitlines()
                                       if x[:1] in "+-" and x[:3] not in ("+++", "---")]})
        else:
            counts["incompetent"] += 1
    return counts, sorted(survivors, key=lambda s: (s["file"], s["line"]))


def run_target(name: str, spec: dict, scale: float, seed: int, log) -> dict:
    """One target, start to report; never raises (a broken target is reported as such)."""
    target_dir = OUT / name
    tree = target_dir / "tree"
    t0 = time.monotonic()
    try:
        _copy_tree(tree)
        cfg = target_dir / "cosmic-ray.toml"
        cfg.write_text(_config(tree, spec))
        session = target_dir / "session.sqlite"
        session.unlink(missing_ok=True)
        env = _env(target_dir, tree)
        cr = [str(Path(sys.executable).with_name("cosmic-ray"))]
        subprocess.run(cr + ["init", str(cfg), str(session)], cwd=tree, env=env, check=True, capture_output=True)
        n = int(round(spec.get("sample", 0) * scale))
        total, equivalent = _sample(session, tree, max(n, 1) if spec.get("sample") else 0, seed)
        log(f"{name}: {total} mutants ({equivalent} equivalent: in annotations), running {n or total - equivalent}, "
            f"budget {spec['budget_s'] * scale:.0f} s")
        base = subprocess.run(cr + ["baseline", str(cfg)], cwd=tree, env=env, capture_output=True, text=True)
        if base.returncode != 0:
            return {"name": name, "error": "the unmutated tests fail (baseline): " + base.stdout[-400:]}
        try:
            subprocess.run(cr + ["exec", str(cfg), str(session)], cwd=tree, env=env, capture_output=True,
                           timeout=spec["budget_s"] * scale, start_new_session=True)
            cut = False
        except subprocess.TimeoutExpired:
            cut = True
        counts, survivors = _results(session)
    except (subprocess.CalledProcessError, OSError) as exc:
        return {"name": name, "error": f"{type(exc).__name__}: {exc}"}
    judged = counts["killed"] + counts["timed_out"] + counts["survived"]
    score = (counts["killed"] + counts["timed_out"]) / judged if judged else float("nan")
    out = {"name": name, "modules": spec["modules"], "tests": spec["tests"], "total": total, "counts": counts,
           "score": score, "cut_by_budget": cut, "wall_s": round(time.monotonic() - t0, 1), "survivors": survivors}
    log(f"{name}: score {score:.0%} ({counts}) in {out['wall_s']:.0f} s" + (" (budget spent)" if cut else ""))
    return out


def _report(results: list[dict], seed: int, scale: float) -> str:
    lines = ["# Mutation testing (`make mutate`)", "",
             f"cosmic-ray, a seeded sample per module (seed {seed}, scale {scale:g}); score = killed / "
             "(killed + survived), a timeout counted as killed.", "",
             "| target | modules | mutants | in annotations | run | killed | timed out | survived | incompetent | "
             "not run | score |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        if "error" in r:
            lines.append(f"| {r['name']} | | | | | | | | | | error: {r['error'][:120]} |")
            continue
        c = r["counts"]
        run = c["killed"] + c["timed_out"] + c["survived"] + c["incompetent"]
        lines.append(f"| {r['name']} | {', '.join(r['modules'])} | {r['total']} | {c['equivalent']} | {run} | "
                     f"{c['killed']} | {c['timed_out']} | {c['survived']} | {c['incompetent']} | {c['not_run']} | "
                     f"{r['score']:.0%} |")
    for r in results:
        if r.get("survivors"):
            lines += ["", f"## Survivors: {r['name']}", ""]
            lines += [f"- {s['file']}:{s['line']} {s['operator']}: `{' / '.join(x.strip() for x in s['diff'])}`"
                      for s in r["survivors"]]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 epilog="Report: build/mutate/report.md and report.json.")
    ap.add_argument("--jobs", type=int, default=2, help="targets run at once (default 2)")
    ap.add_argument("--only", nargs="+", metavar="NAME", help="run only these targets")
    ap.add_argument("--scale", type=float, default=1.0, help="multiply every sample and budget (default 1)")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    args = ap.parse_args(argv)
    targets = tomllib.loads(TARGETS.read_text())
    unknown = sorted(set(args.only or ()) - set(targets))
    if unknown:
        print(f"mutate: unknown target {unknown[0]!r}; targets: {', '.join(targets)}", file=sys.stderr)
        return 2
    if not 0 < args.scale <= 10 or args.jobs < 1:
        print("mutate: --scale must be in (0, 10] and --jobs at least 1", file=sys.stderr)
        return 2
    names = args.only or list(targets)
    OUT.mkdir(parents=True, exist_ok=True)
    log = lambda text: print(f"[{time.strftime('%H:%M:%S')}] {text}", flush=True)   # noqa: E731
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(pool.map(lambda n: run_target(n, targets[n], args.scale, args.seed, log), names))
    (OUT / "report.json").write_text(json.dumps(results, indent=1))
    text = _report(results, args.seed, args.scale)
    (OUT / "report.md").write_text(text)
    print(text.split("\n## ")[0])
    return 0


if __name__ == "__main__":
    sys.exit(main())
