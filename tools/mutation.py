"""Mutation testing of canav's core modules with cosmic-ray (``make mutation``).

Each core module is mutated in a private copy of the repository (``build/mutation/tree``), never
in the work tree, so an interrupted run cannot leave a mutant behind in ``src/``.  For each module
cosmic-ray makes every mutant (one operator at one place), runs the module's own narrow test
selection (``pytest -x``, no doctests) and records killed / survived / timed-out.

numba: a mutant inside an ``@njit(cache=True)`` function must be compiled again.  numba's on-disk
cache is keyed on the source file's modification stamp, so rewriting the mutated file invalidates
its own kernels; but the kinematic kernel compiles functions that live in ``robot/contact.py`` and
``robot/body.py`` (and the metrics' clearance kernel those of ``robot/contact.py``), and their
cache entries are stamped with their own file only.  The test
command therefore runs every mutant with ``NUMBA_CACHE_DIR`` set to a fresh copy of a cache built
once from the unmutated tree, less the entries of every module that compiles the mutated file
(``REJIT`` below), so each mutant runs through the compiled path it changes.

Usage::

    python tools/mutation.py                 # every module in MODULES, one after another
    python tools/mutation.py io stats        # only these
    python tools/mutation.py --retest io     # run io.py's survivors again (after new tests)
    python tools/mutation.py --report        # print the table of the sessions already run
    python tools/mutation.py --report --survivors io   # and the live survivors of io.py

Sessions are kept in ``build/mutation/<name>.sqlite``; a rerun continues where it stopped
(``cosmic-ray exec`` only runs pending mutants).  One worker per session; each module has its own
tree (``build/mutation/trees/<name>``) and numba cache, so two sessions on different modules can
run at the same time (``python tools/mutation.py ca_fast & python tools/mutation.py executor``).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "mutation"
TREES = BUILD / "trees"
EQUIVALENT = ROOT / "tools" / "mutation_equivalent.txt"

# name -> (module file relative to src/canav, test files)
MODULES: dict[str, tuple[str, list[str]]] = {
    "io": ("io.py", ["tests/test_io.py"]),
    "stats": ("experiment/stats.py", ["tests/test_experiment_stats.py"]),
    "run_seeds": ("experiment/montecarlo.py",
                  ["tests/test_experiment_reproduce.py::test_run_seeds_literal",
                   "tests/test_experiment_montecarlo.py::test_run_seeds_depend_only_on_base_and_index"]),
    "path": ("planning/path.py", ["tests/test_planning.py", "tests/test_tiebreak.py"]),
    "planner": ("planning/planner.py", ["tests/test_planning.py", "tests/test_tiebreak.py",
                                         "tests/test_planner_exact.py"]),
    "config": ("planning/config.py", ["tests/test_planning.py", "tests/test_tiebreak.py"]),
    "ca_fast": ("ca/fast.py", ["tests/test_ca.py", "tests/test_ca_edges.py",
                               "tests/test_tiebreak.py"]),
    "ca_reference": ("ca/reference.py", ["tests/test_ca.py", "tests/test_ca_edges.py",
                                         "tests/test_tiebreak.py",
                                         "tests/test_ca_reference_exact.py"]),
    "ca_heading": ("ca/heading.py", ["tests/test_heading_exact.py", "tests/test_ca_heading.py"]),
    "odometry": ("robot/odometry.py", ["tests/test_robot_physics.py", "tests/test_robot_exact.py"]),
    "contact": ("robot/contact.py", ["tests/test_robot_physics.py", "tests/test_robot_kernel.py",
                                     "tests/test_robot_exact.py"]),
    "executor": ("robot/executor.py", ["tests/test_robot_physics.py", "tests/test_robot_exact.py",
                                       "tests/test_robot_kernel.py",
                                       "tests/test_executor_dispatch.py",
                                       "tests/test_mujoco_engine.py"]),
    "kinematic": ("robot/engines/kinematic.py", ["tests/test_robot_physics.py",
                                                 "tests/test_robot_kernel.py",
                                                 "tests/test_robot_exact.py",
                                                 "tests/test_executor_dispatch.py",
                                                 "tests/test_engine_exact.py",
                                                 "tests/test_diffdrive_body.py"]),
    "kernel": ("robot/engines/kinematic_kernel.py", ["tests/test_robot_kernel.py",
                                                     "tests/test_robot_exact.py",
                                                     "tests/test_executor_dispatch.py",
                                                     "tests/test_engine_exact.py"]),
    "body": ("robot/body.py", ["tests/test_robot_physics.py", "tests/test_robot_kernel.py",
                               "tests/test_robot_exact.py", "tests/test_executor_dispatch.py",
                               "tests/test_mujoco_engine.py", "tests/test_engine_exact.py",
                               "tests/test_diffdrive_body.py"]),
    "metrics": ("navigation/metrics.py", ["tests/test_run.py", "tests/test_metrics.py"]),
    "umbmark": ("calibration/umbmark.py", ["tests/test_calibration.py",
                                           "tests/test_umbmark_calibrated.py",
                                           "tests/test_umbmark_exact.py"]),
    "formulas": ("calibration/formulas.py", ["tests/test_calibration.py",
                                             "tests/test_calibration_methods.py",
                                             "tests/test_umbmark_formulas_exact.py"]),
    "procedure": ("calibration/procedure.py", ["tests/test_calibration.py",
                                               "tests/test_umbmark_calibrated.py",
                                               "tests/test_calibration_methods.py",
                                               "tests/test_square_test_exact.py",
                                               "tests/test_umbmark_exact.py"]),
    "ros": ("maps/ros.py", ["tests/test_maps_ros.py", "tests/test_maps_ros_exact.py"]),
    "image": ("maps/image.py", ["tests/test_maps_ros.py", "tests/test_maps_image_exact.py"]),
}

# name -> the only function mutated (a module whose other parts are not core)
ONLY = {"run_seeds": "run_seeds"}

# module file -> other files whose numba cache entries compile it
REJIT = {
    "robot/contact.py": ["robot/engines/kinematic_kernel.py", "navigation/metrics.py"],
    "robot/body.py": ["robot/engines/kinematic_kernel.py"],
}


def tree(name: str) -> Path:
    """The private copy of the repository that session ``name`` mutates."""
    return TREES / name


def base_cache(name: str) -> Path:
    """The numba cache built from ``tree(name)`` unmutated.  numba keys a cache entry on the
    source file's path and stamp, so each tree needs its own."""
    return TREES / f"{name}.numba-cache"


def _copy_tree(name: str) -> None:
    dest = tree(name)
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.nbi", "*.nbc", "*.egg-info")
    for part in ("src", "tests", "data"):
        if (ROOT / part).exists():
            shutil.copytree(ROOT / part, dest / part, ignore=ignore)
    shutil.copy2(ROOT / "pyproject.toml", dest / "pyproject.toml")


def _env(name: str) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(tree(name) / "src")
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    env["CANAV_MUTATION_CACHE"] = str(base_cache(name))
    module = MODULES[name][0]
    env["CANAV_MUTATION_STALE"] = ",".join(
        sorted({Path(module).stem, *(Path(m).stem for m in REJIT.get(module, []))}))
    return env


def _warm_cache(name: str) -> None:
    """Compile every kernel once from the unmutated tree into ``base_cache(name)``."""
    cache = base_cache(name)
    if cache.exists():
        shutil.rmtree(cache)
    env = _env(name) | {"NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
                           "-o", "addopts=", "tests/test_ca.py", "tests/test_robot_kernel.py",
                           "tests/test_run.py", "-k", "not slow"],
                          cwd=tree(name), env=env, capture_output=True, text=True)
    if done.returncode != 0:
        # every mutant would count as killed: stop instead
        raise SystemExit(f"{name}: the unmutated tree fails its tests:\n{done.stdout[-3000:]}")


def _config(name: str) -> Path:
    module, tests = MODULES[name]
    runner = [sys.executable, str(ROOT / "tools" / "mutation_test.py"), module, *tests]
    text = "\n".join([
        "[cosmic-ray]",
        f'module-path = "src/canav/{module}"',
        "timeout = 150.0",
        "excluded-modules = []",
        f"test-command = {json.dumps(' '.join(runner))}",
        "",
        "[cosmic-ray.distributor]",
        'name = "local"',
        "",
    ])
    path = BUILD / f"{name}.toml"
    path.write_text(text)
    return path


def _cr(name: str, *args: str) -> None:
    subprocess.run([sys.executable, "-m", "cosmic_ray.cli", *args], cwd=tree(name),
                   env=_env(name), check=True)


def run(name: str, sample: float = 1.0) -> None:
    _copy_tree(name)
    _warm_cache(name)
    config = _config(name)
    session = BUILD / f"{name}.sqlite"
    if not session.exists():
        _cr(name, "init", str(config), str(session))
        skip_unmodelled(session, tree(name) / "src" / "canav" / MODULES[name][0],
                        ONLY.get(name))
        if sample < 1.0:
            keep_sample(name, sample)
    _cr(name, "exec", str(config), str(session))


def _sample_file(name: str) -> Path:
    return BUILD / f"{name}.sample.json"


def keep_sample(name: str, fraction: float) -> None:
    """Keep a uniform random ``fraction`` of session ``name``'s mutants (seeded by the module
    name, so the same sample every time) and drop the others; the population is recorded for
    the report.  Random mutant sampling (Wong & Mathur 1995) estimates the score of the whole
    population; the report gives the estimate's Wilson 95 % interval."""
    import random
    import zlib

    con = sqlite3.connect(BUILD / f"{name}.sqlite")
    jobs = sorted(j for (j,) in con.execute(
        "select job_id from mutation_specs where job_id not in"
        " (select job_id from work_results where worker_outcome = 'SKIPPED')"))
    rng = random.Random(zlib.crc32(name.encode()))
    kept = set(rng.sample(jobs, max(1, round(fraction * len(jobs)))))
    for job in jobs:
        if job not in kept:
            con.execute("delete from mutation_specs where job_id = ?", (job,))
            con.execute("delete from work_items where job_id = ?", (job,))
    con.commit()
    con.close()
    _sample_file(name).write_text(json.dumps({"fraction": fraction, "population": len(jobs),
                                              "sampled": len(kept)}))
    print(f"{name}: a sample of {len(kept)} of {len(jobs)} mutants ({fraction:.0%})")


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * (p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5
    return centre - half, centre + half


def annotation_spans(source: str) -> list[tuple[int, int, int, int]]:
    """(row, col, end row, end col) of every type annotation in ``source``: never evaluated, as
    every module has ``from __future__ import annotations``."""
    import ast

    spans = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            note = node.returns
        elif isinstance(node, (ast.arg, ast.AnnAssign)):
            note = node.annotation
        else:
            continue
        if note is not None:
            spans.append((note.lineno, note.col_offset, note.end_lineno, note.end_col_offset))
    return spans


#: The selective operator set (after Offutt et al. 1996, "An experimental determination of
#: sufficient mutant operators"): an arithmetic operator becomes its inverse (+ -, * /, // /),
#: ** becomes *, a bitwise one its counterpart (& |, ^ &, << >>); a comparison moves its
#: boundary (< <=, > >=), flips (< >, <= >=) or negates (== !=, is / is not, in / not in); a
#: unary operator is dropped or a minus becomes a plus. Every other cosmic-ray core operator
#: (numbers +-1, not inserted, True/False, and/or, zero-iteration loops, exception types,
#: break/continue, ...) is kept whole. The other replacements (``a * b`` -> ``a << b`` etc.)
#: mostly raise a TypeError on floats and would multiply the run time by about three.
SELECTIVE = {
    "ReplaceBinaryOperator": {("Add", "Sub"), ("Sub", "Add"), ("Mul", "Div"), ("Div", "Mul"),
                              ("FloorDiv", "Div"), ("Div", "FloorDiv"), ("Mod", "FloorDiv"),
                              ("Pow", "Mul"), ("BitAnd", "BitOr"), ("BitOr", "BitAnd"),
                              ("BitXor", "BitAnd"), ("LShift", "RShift"), ("RShift", "LShift")},
    "ReplaceComparisonOperator": {("Lt", "LtE"), ("LtE", "Lt"), ("Gt", "GtE"), ("GtE", "Gt"),
                                  ("Lt", "Gt"), ("Gt", "Lt"), ("LtE", "GtE"), ("GtE", "LtE"),
                                  ("Eq", "NotEq"), ("NotEq", "Eq"), ("Is", "IsNot"),
                                  ("IsNot", "Is"), ("In", "NotIn"), ("NotIn", "In")},
    "ReplaceUnaryOperator": {("Delete", "Not"), ("Delete", "USub"), ("Delete", "Invert"),
                             ("USub", "UAdd"), ("Delete", "UAdd")},
}


def selected(operator: str) -> bool:
    """Whether ``operator`` (e.g. ``core/ReplaceBinaryOperator_Add_Sub``) is in the set run."""
    family, _, pair = operator.removeprefix("core/").partition("_")
    if family not in SELECTIVE:
        return True
    return tuple(pair.split("_")) in SELECTIVE[family]


def _function_lines(source: str, name: str) -> tuple[int, int]:
    import ast

    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return node.lineno, node.end_lineno
    raise SystemExit(f"no function {name}")


def skip_unmodelled(session: Path, module: Path, only: str | None = None) -> None:
    """Drop the mutants outside :data:`SELECTIVE` (and outside function ``only``); mark as skipped those that cannot change
    behaviour by construction: inside a type
    annotation (strings under ``from __future__ import annotations``), on a line marked
    ``# pragma: no cover`` (platform fallbacks) or ``# pragma: no mutate``."""
    source = module.read_text()
    spans = annotation_spans(source)
    text = source.splitlines()
    first, last = _function_lines(source, only) if only else (1, len(text))
    con = sqlite3.connect(session)
    rows = con.execute("select job_id, start_pos_row, start_pos_col, operator_name"
                       " from mutation_specs").fetchall()
    skipped = 0
    for job, row, col, operator in rows:
        line = text[row - 1]
        if not selected(operator) or not first <= row <= last:
            con.execute("delete from mutation_specs where job_id = ?", (job,))
            con.execute("delete from work_items where job_id = ?", (job,))
            continue
        if any((r0, c0) <= (row, col) < (r1, c1) for r0, c0, r1, c1 in spans) or "pragma: no cover" in line or "pragma: no mutate" in line:
            con.execute("insert or replace into work_results (worker_outcome, output, test_outcome,"
                        " diff, job_id) values ('SKIPPED', NULL, NULL, NULL, ?)", (job,))
            skipped += 1
    con.commit()
    kept = con.execute("select count(*) from mutation_specs").fetchone()[0]
    con.close()
    print(f"{module.name}: {len(rows)} cosmic-ray mutants, {kept} in the selective set, "
          f"{skipped} of them skipped (annotations, pragmas)")


def load_equivalent() -> dict[tuple[str, int, str, str], str]:
    """The surviving mutants judged equivalent (tools/mutation_equivalent.txt), one a line:
    ``module-file:line:operator | the mutated line | reason``."""
    out = {}
    for line in EQUIVALENT.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        where, mutated, reason = (part.strip() for part in line.split(" | ", 2))
        module, row, op = where.split(":", 2)
        out[(module, int(row), op, mutated)] = reason
    return out


def mutated_line(diff: str) -> str:
    """The changed line of a cosmic-ray diff, stripped."""
    for line in diff.splitlines():
        if line.startswith("+") and not line.startswith("+++"):
            return line[1:].strip()
    return ""


def outcomes(name: str) -> list[tuple[int, str, str, str]]:
    """(line, operator, outcome, diff) of every mutant of session ``name``."""
    con = sqlite3.connect(BUILD / f"{name}.sqlite")
    rows = con.execute(
        "select s.start_pos_row, s.operator_name, coalesce(r.test_outcome, r.worker_outcome, 'PENDING'),"
        " coalesce(r.diff, '') from mutation_specs s left join work_results r using(job_id)"
        " order by s.start_pos_row").fetchall()
    con.close()
    return rows


def report(names: list[str], survivors: bool = False) -> None:
    equivalent = load_equivalent()
    print(f"| module | mutants | skipped | killed | survived (equivalent) | pending | score |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name in names:
        if not (BUILD / f"{name}.sqlite").exists():
            continue
        module = MODULES[name][0]
        label = module + (f" ({ONLY[name]})" if name in ONLY else "")
        rows = outcomes(name)
        tally = {k: 0 for k in ("KILLED", "SURVIVED", "SKIPPED", "PENDING", "INCOMPETENT")}
        eq = 0
        live = []
        for row, op, outcome, diff in rows:
            if outcome == "SURVIVED" and (module, row, op, mutated_line(diff)) in equivalent:
                eq += 1
            elif outcome == "SURVIVED":
                live.append((row, op, diff))
            tally[outcome] = tally.get(outcome, 0) + 1
        killed = tally["KILLED"] + tally["INCOMPETENT"]   # incompetent: the mutant does not even run
        counted = killed + tally["SURVIVED"] - eq
        score = f"{100 * killed / counted:.1f} %" if counted else "n/a"
        if _sample_file(name).exists():
            meta = json.loads(_sample_file(name).read_text())
            lo, hi = wilson(killed, counted)
            label += f" (sample {meta['sampled']} of {meta['population']})"
            score += f" [{100 * lo:.1f}, {100 * hi:.1f}]"
        print(f"| {label} | {len(rows)} | {tally['SKIPPED']} | {killed} | {tally['SURVIVED']} ({eq}) "
              f"| {tally['PENDING']} | {score} |")
        if survivors:
            for row, op, diff in live:
                print(f"\n{module}:{row}:{op}\n{diff}")


def drop_live_survivors(name: str) -> int:
    """Make the live (not equivalent) survivors of session ``name`` pending again, so that the
    next ``exec`` reruns them; the equivalent ones cannot be killed and keep their result."""
    module = MODULES[name][0]
    equivalent = load_equivalent()
    con = sqlite3.connect(BUILD / f"{name}.sqlite")
    rows = con.execute("select s.job_id, s.start_pos_row, s.operator_name, coalesce(r.diff, '')"
                       " from mutation_specs s join work_results r using(job_id)"
                       " where r.test_outcome = 'SURVIVED'").fetchall()
    live = [job for job, row, op, diff in rows
            if (module, row, op, mutated_line(diff)) not in equivalent]
    for job in live:
        con.execute("delete from work_results where job_id = ?", (job,))
    con.commit()
    con.close()
    return len(live)


def equivalents_table() -> None:
    """Print tools/mutation_equivalent.txt as the markdown table of docs/testing.md."""
    print("| module:line | mutant | why no test can kill it |")
    print("|---|---|---|")
    for (module, row, op, mutated), reason in sorted(load_equivalent().items()):
        mutant = f"`{mutated}`".replace("|", "\\|") if mutated else "(the line removed)"
        print(f"| {module}:{row} | {op.removeprefix('core/')}: {mutant} | {reason} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("modules", nargs="*", help=f"some of: {' '.join(MODULES)}")
    parser.add_argument("--report", action="store_true", help="only print the score table")
    parser.add_argument("--retest", action="store_true",
                        help="run the live (not equivalent) surviving mutants again (after adding tests)")
    parser.add_argument("--sample", type=float, default=1.0, metavar="F",
                        help="a new session keeps a seeded random fraction F of the mutants")
    parser.add_argument("--equivalents", action="store_true",
                        help="print the equivalent mutants as a markdown table and stop")
    parser.add_argument("--survivors", action="store_true",
                        help="also print each surviving mutant not listed as equivalent")
    args = parser.parse_args()
    if args.equivalents:
        equivalents_table()
        return
    names = args.modules or list(MODULES)
    unknown = [n for n in names if n not in MODULES]
    if unknown:
        parser.error(f"unknown module(s): {' '.join(unknown)}")
    BUILD.mkdir(parents=True, exist_ok=True)
    if not args.report:
        try:
            import cosmic_ray  # noqa: F401
        except ImportError:
            raise SystemExit("tools/mutation.py: cosmic-ray is not installed; "
                             "run `make mutation` (it installs the dev extra)") from None
        for name in names:
            if args.retest and (BUILD / f"{name}.sqlite").exists():
                drop_live_survivors(name)
            run(name, args.sample)
    report(names, survivors=args.survivors)


if __name__ == "__main__":
    main()
