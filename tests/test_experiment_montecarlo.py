"""Monte Carlo machinery: seeds, batches, local pool, Dask cluster (real subprocesses), resume."""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from canav.io import atomic_write_text
from canav.errors import InputError
from canav.experiment import montecarlo as mc

TESTS = Path(__file__).resolve().parent
BIN = Path(sys.executable).parent


def toy_job(params):
    """Deterministic pure job: a few seeded draws from the run's streams."""
    s = mc.run_seeds(params["seed"], params["index"])
    rng = np.random.default_rng(s["navigation"])
    x = rng.normal(size=3)
    return [{"index": params["index"], "approach": a, "value": float(x[k]) * (k + 1),
             "robot_seed": s["robot"]} for k, a in enumerate(("a", "b"))]


def failing_job(params):
    if params["index"] == params["fail_at"]:
        raise RuntimeError("boom")
    return toy_job(params)


def slow_job(params):
    """toy_job after a short sleep (for the Ctrl-C tests)."""
    time.sleep(params["sleep"])
    return toy_job(params)


def jobs(n, seed=0, **extra):
    return [mc.Job(f"run-{i:06d}", {"seed": seed, "index": i, **extra}) for i in range(n)]


def test_run_seeds_depend_only_on_base_and_index():
    a = mc.run_seeds(5, 10)
    assert a == mc.run_seeds(5, 10)
    assert a != mc.run_seeds(5, 11) and a != mc.run_seeds(6, 10)
    assert len(set(a.values())) == len(a)          # independent streams
    # the documented derivation, literally
    ss = np.random.SeedSequence(5, spawn_key=(10,)).spawn(len(mc.STREAMS))
    assert a["robot"] == int(ss[0].generate_state(1, np.uint64)[0])


@pytest.mark.parametrize("bad", [-1, 1.5, "x", True, None])
def test_bad_seed_is_input_error(bad):
    with pytest.raises(InputError, match="--seed"):
        mc.check_seed(bad)


def test_serial_results_in_job_order_and_chunk_independent():
    ref = mc.execute(toy_job, jobs(7), workers=1, chunk_size=1)
    assert [k for k, _ in ref] == [f"run-{i:06d}" for i in range(7)]
    for size in (2, 3, 100):
        assert mc.execute(toy_job, jobs(7), workers=1, chunk_size=size) == ref
    # reversed submission order gives the same rows per key
    rev = dict(mc.execute(toy_job, jobs(7)[::-1], workers=1, chunk_size=2))
    assert rev == dict(ref)


def test_process_pool_equals_serial():
    ref = mc.execute(toy_job, jobs(9), workers=1)
    rep = mc.ExecutionReport()
    got = mc.execute(toy_job, jobs(9), workers=2, chunk_size=2, report=rep)
    assert got == ref
    assert rep.run == 9 and rep.where == "local x2"


def test_store_resume_skips_done_and_loses_nothing(tmp_path):
    store_dir = tmp_path / "store"
    ref = mc.execute(toy_job, jobs(6), workers=1)
    # a run killed after job 3: the batches before it are in the store
    store = mc.RunStore(store_dir, {"seed": 0})
    with pytest.raises(RuntimeError):
        mc.execute(failing_job, jobs(6, fail_at=3), workers=1, chunk_size=1, store=store)
    done = store.load()
    assert sorted(done) == [f"run-{i:06d}" for i in range(3)]
    assert not list(store_dir.glob(".*.tmp"))          # no half-written part
    # resume: only the missing jobs are computed, the result is identical
    store = mc.RunStore(store_dir, {"seed": 0}, resume=True)
    calls = []
    rep = mc.ExecutionReport()
    got = mc.execute(toy_job, jobs(6), workers=1, store=store, report=rep,
                     progress=calls.append)
    assert rep.skipped == 3 and rep.run == 3 and sum(calls) == 6
    assert got == ref
    # every part line is valid JSON with a key and rows
    for part in store_dir.glob("part-*.jsonl"):
        for line in part.read_text().splitlines():
            rec = json.loads(line)
            assert set(rec) == {"key", "rows"}


def test_resume_with_other_settings_is_input_error(tmp_path):
    mc.RunStore(tmp_path / "s", {"seed": 0, "noise": 0.1})
    with pytest.raises(InputError, match="noise"):
        mc.RunStore(tmp_path / "s", {"seed": 0, "noise": 0.2}, resume=True)


def test_without_resume_store_restarts(tmp_path):
    store = mc.RunStore(tmp_path / "s", {"seed": 0})
    mc.execute(toy_job, jobs(3), workers=1, store=store)
    store = mc.RunStore(tmp_path / "s", {"seed": 0})
    assert store.load() == {}


def test_atomic_write_replaces(tmp_path):
    p = tmp_path / "x.json"
    atomic_write_text(p, "one")
    atomic_write_text(p, "two")
    assert p.read_text() == "two" and [q.name for q in tmp_path.iterdir()] == ["x.json"]


def test_unwritable_out_is_input_error(tmp_path, monkeypatch):
    # works as root too: a path under a regular file cannot be created by anyone
    f = tmp_path / "file"
    f.write_text("")
    with pytest.raises(InputError, match=r"--out .*file/sub: cannot create directory"):
        mc.prepare_out_dir(f / "sub")
    with pytest.raises(InputError, match=r"--runs-dir .*file: cannot create directory"):
        mc.prepare_out_dir(f, option="--runs-dir")
    # a directory the write probe cannot write into (root ignores mode bits, so refuse the probe)
    def refuse(**_):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(mc.tempfile, "mkstemp", refuse)
    with pytest.raises(InputError, match=r"--out .*ro: directory is not writable \(Permission denied\)"):
        mc.prepare_out_dir(tmp_path / "ro")
    monkeypatch.undo()
    made = mc.prepare_out_dir(tmp_path / "new" / "deep")
    assert made.is_dir() and list(made.iterdir()) == []


def test_bad_scheduler_is_input_error_quickly():
    port = _free_port()
    t0 = time.perf_counter()
    with pytest.raises(InputError, match="--scheduler"):
        mc.execute(toy_job, jobs(2), scheduler=f"tcp://127.0.0.1:{port}")
    assert time.perf_counter() - t0 < 20
    with pytest.raises(InputError, match="--scheduler"):
        mc.connect("nonsense")


# ------------------------------------------------------------------------- a real Dask cluster
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dask_cli() -> list[str]:
    exe = BIN / "dask"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "dask"]


@pytest.fixture(scope="session")
def dask_cluster(tmp_path_factory):
    """A scheduler and one worker (2 threads) as separate processes on 127.0.0.1."""
    log = tmp_path_factory.mktemp("dask")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(TESTS), env.get("PYTHONPATH", "")])
    procs = []

    def start(args, name):
        fh = open(log / f"{name}.log", "wb")
        p = subprocess.Popen(_dask_cli() + args, stdout=fh, stderr=subprocess.STDOUT, env=env,
                             cwd=log)
        procs.append((p, fh))
        return p

    try:
        start(["scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
              "scheduler")
        start(["worker", address, "--nworkers", "1", "--nthreads", "2", "--no-dashboard",
               "--host", "127.0.0.1"], "worker")
        from distributed import Client
        deadline = time.monotonic() + 60
        ready = False
        while time.monotonic() < deadline and not ready:
            try:
                with Client(address, timeout="2s") as c:
                    c.wait_for_workers(1, timeout=5)
                    ready = True
            except Exception:
                time.sleep(0.5)
        if not ready:
            pytest.skip("could not start a local Dask cluster: "
                        + (log / "scheduler.log").read_text()[-500:])
        yield address
    finally:
        for p, fh in reversed(procs):
            p.terminate()
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=5)
            fh.close()


def test_dask_cluster_equals_local(dask_cluster, tmp_path):
    ref = mc.execute(toy_job, jobs(8), workers=1)
    rep = mc.ExecutionReport()
    store = mc.RunStore(tmp_path / "s", {"seed": 0})
    got = mc.execute(toy_job, jobs(8), scheduler=dask_cluster, chunk_size=3, store=store,
                     report=rep)
    assert got == ref
    assert rep.where.startswith("dask") and rep.workers == 2
    assert dict(store.load()) == dict(ref)


def test_dask_reproduce_equals_local_and_resumed(dask_cluster, tmp_path):
    """The real study on the cluster gives the local result bit for bit, also when resumed."""
    import pandas as pd

    from canav.experiment.reproduce import ReproduceConfig, reproduce

    cfg = ReproduceConfig(seed=5)
    local = reproduce(cfg, runs=3, workers=1).table
    half = reproduce(cfg, runs=2, scheduler=dask_cluster, out=tmp_path / "o", figures=False)
    assert half.execution.where.startswith("dask")
    full = reproduce(cfg, runs=3, scheduler=dask_cluster, out=tmp_path / "o", resume=True,
                     figures=False)
    assert full.execution.skipped == 2 and full.execution.run == 1
    pd.testing.assert_frame_equal(full.table, local, check_exact=True)


def cap_job(params):
    """The cell cap the worker that runs this job applies."""
    from canav.grid import max_cells
    return [{"index": params["index"], "cap": max_cells()}]


def test_dask_workers_apply_the_submitters_cell_cap(dask_cluster, monkeypatch):
    """``--max-cells`` (``$CANAV_MAX_CELLS`` in the parent) reaches workers that were started
    without it."""
    from canav.grid import DEFAULT_MAX_CELLS, MAX_CELLS_ENV

    monkeypatch.setenv(MAX_CELLS_ENV, "12345")
    got = mc.execute(cap_job, jobs(3), scheduler=dask_cluster, chunk_size=1)
    assert sorted(r["cap"] for _, rows in got for r in rows) == [12345] * 3
    monkeypatch.delenv(MAX_CELLS_ENV)
    got = mc.execute(cap_job, jobs(2), scheduler=dask_cluster, chunk_size=1)
    assert [r["cap"] for _, rows in got for r in rows] == [DEFAULT_MAX_CELLS] * 2


def test_progress_bar_on_a_terminal(monkeypatch):
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    seen = []
    with mc.progress_bar(4, description="t") as advance:
        got = mc.execute(toy_job, jobs(4), workers=1, chunk_size=1,
                         progress=lambda n: (seen.append(n), advance(n)))
    assert sum(seen) == 4 and len(got) == 4
    with mc.progress_bar(4, enabled=False) as advance:   # --quiet: a no-op
        advance(4)


# --- Ctrl-C: a real SIGINT to the process group ------------------------------------------------
INTERRUPT_SCRIPT = """
import sys
from canav.errors import Interrupted
from canav.experiment import montecarlo as mc
from test_experiment_montecarlo import jobs, slow_job

if __name__ == "__main__":
    out, sched = sys.argv[1], (sys.argv[2] if len(sys.argv) > 2 else None)
    store = mc.RunStore(out, {"seed": 0})
    try:
        mc.execute(slow_job, jobs(120, sleep=0.25), workers=2, scheduler=sched, store=store,
                   chunk_size=1)
    except Interrupted as exc:
        print(exc.saved, exc.total, flush=True)
        sys.exit(130)
    print("finished")
"""


def _interrupt(tmp_path, *extra):
    import signal

    script = tmp_path / "study.py"
    script.write_text(INTERRUPT_SCRIPT)
    out = tmp_path / "store"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    p = subprocess.Popen([sys.executable, str(script), str(out), *extra], env=env, text=True,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while len(list(out.glob("part-*.jsonl"))) < 3 and time.monotonic() < deadline:
            assert p.poll() is None, p.stderr.read()
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGINT)
        t0 = time.monotonic()
        stdout, stderr = p.communicate(timeout=20)
        stopped_s = time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    return p.returncode, stdout, stderr, stopped_s, mc.RunStore(out, {"seed": 0}, resume=True).load()


def test_ctrl_c_stops_the_local_workers_at_once_and_keeps_finished_runs(tmp_path):
    code, stdout, stderr, stopped_s, stored = _interrupt(tmp_path)
    assert code == 130, stderr
    saved, total = map(int, stdout.split())
    assert total == 120 and 3 <= saved < 120
    assert saved == len(stored)                      # every finished run is in the store
    assert stopped_s < 5 and "Traceback" not in stderr
    ref = dict(mc.execute(toy_job, jobs(120), workers=1))
    assert all(stored[k] == ref[k] for k in stored)  # and it is the right result


def test_ctrl_c_stops_a_dask_run_and_keeps_finished_runs(dask_cluster, tmp_path):
    code, stdout, stderr, stopped_s, stored = _interrupt(tmp_path, dask_cluster)
    assert code == 130, stderr
    saved, total = map(int, stdout.split())
    assert total == 120 and 3 <= saved < 120 and saved == len(stored)
    assert stopped_s < 10 and "Traceback" not in stderr


def test_cli_interrupted_prints_the_resume_command(monkeypatch, tmp_path, cli):
    from canav.errors import Interrupted

    def stop(*args, **kwargs):
        raise Interrupted(3, 10)

    monkeypatch.setattr(mc, "execute", stop)
    code, out, err = cli("reproduce", "--runs", "10", "-q", "--out", tmp_path / "o", "--force")
    assert code == 130
    assert err == (f"interrupted: 3 of 10 runs saved; resume with canav reproduce --runs 10 -q "
                   f"--out {tmp_path / 'o'} --resume\n")


UNGUARDED_SCRIPT = """
from canav.experiment import montecarlo as mc
from test_experiment_montecarlo import jobs, toy_job
mc.execute(toy_job, jobs(4), workers=2, chunk_size=1)   # what reproduce() and sweep() call
print("finished")
"""


def test_unguarded_script_fails_with_one_line_about_the_main_guard(tmp_path):
    script = tmp_path / "unguarded.py"
    script.write_text(UNGUARDED_SCRIPT)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=120,
                       env=env)
    assert r.returncode != 0 and "finished" not in r.stdout
    assert 'if __name__ == "__main__":' in r.stderr
    assert "bootstrapping phase" not in r.stderr     # not multiprocessing's long explanation
    assert r.stderr.count("\n") < 15                 # a short traceback ending in one line


def test_dask_mujoco_engine_equals_local(dask_cluster):
    """Workers build their own MuJoCo model; the cluster's rows equal the local ones bit for bit."""
    pytest.importorskip("mujoco")
    from canav.experiment.reproduce import job_params, navigation_job

    job = [mc.Job("mj-0", job_params(index=0, seed=0, approaches=["behring"],
                                     overrides={"engine": "mujoco"}))]
    local = mc.execute(navigation_job, job, workers=1)
    rep = mc.ExecutionReport()
    remote = mc.execute(navigation_job, job, scheduler=dask_cluster, report=rep)
    assert rep.where.startswith("dask")
    assert remote == local
    assert local[0][1][0]["time_s"] > 100          # a whole paper route was driven


def test_ctrl_c_inside_the_bookkeeping_of_a_batch_waits_for_it_to_end():
    import signal

    from canav.experiment.workers import InterruptGuard

    done = []
    with InterruptGuard() as guard:
        with pytest.raises(KeyboardInterrupt):
            with guard.critical():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)          # the signal has arrived: still inside, not raised
                done.append("stored")
                done.append("counted")
        assert done == ["stored", "counted"]
        with pytest.raises(KeyboardInterrupt):   # outside a critical section: at once
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
