"""Shared fixtures: an external dask cluster on 127.0.0.1 for the study and robustness tests, and
the one-by-one flight inputs of a Monte Carlo sample."""

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass

import pytest

MARKED_FILES = {
    "browser": {"test_viz_browser.py", "test_browser_missing.py"},
    "dask": {"test_study.py", "test_robustness.py"},
    "notebooks": {"test_notebooks.py"},
    "slow": {"test_bench.py", "test_doc_blocks.py", "test_docs.py", "test_any_scene.py",
             "test_bench_generated.py", "test_notebooks.py"},
}  # fmt: skip
"""The markers of whole test files (``pytest -m "not slow and not browser"`` runs the rest in a
few minutes; ``pytest tests/planning/test_geometry.py`` one layer's file in seconds)."""


def pytest_collection_modifyitems(config, items):
    for item in items:
        for marker, files in MARKED_FILES.items():
            if item.path.name in files:
                item.add_marker(getattr(pytest.mark, marker))


def _wait_for(predicate, timeout, what):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    raise TimeoutError(f"timed out waiting for {what}")


@dataclass(frozen=True)
class ExternalCluster:
    address: str
    worker_cli_pid: int
    """The ``dask worker`` process; its nannies spawn the worker processes."""

    def worker_pids(self) -> list[int]:
        import psutil

        return [
            c.pid
            for c in psutil.Process(self.worker_cli_pid).children(recursive=True)
            if any("spawn_main" in part for part in c.cmdline())
        ]

    def wait_for_workers(self, n=2):
        from distributed import Client

        with Client(self.address, timeout="10s") as client:
            client.wait_for_workers(n, timeout=60)

    def worker_killer(self):
        """``(kill_a_worker, killed)``: a callback that, at its first call (whatever it is
        passed), kills a busy worker process with SIGKILL and appends its pid to ``killed``;
        both workers are up when it is made."""
        self.wait_for_workers(2)
        killed = []

        def kill_a_worker(*_):
            if not killed:
                victim = self.worker_pids()[0]
                os.kill(victim, signal.SIGKILL)
                killed.append(victim)

        return kill_a_worker, killed


@pytest.fixture(scope="module")
def external_cluster(tmp_path_factory):
    """A ``dask scheduler`` and a ``dask worker`` (2 processes, 1 thread each) on 127.0.0.1."""
    from distributed import Client

    tmp = tmp_path_factory.mktemp("cluster")
    sched_file = tmp / "scheduler.json"
    procs = []

    def start(*args):
        p = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_" + args[0], *args[1:]],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            cwd=tmp,
            start_new_session=True,
        )
        procs.append(p)
        return p

    try:
        start(
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            "0",
            "--no-dashboard",
            "--scheduler-file",
            str(sched_file),
        )
        _wait_for(sched_file.exists, 30, "the scheduler file")
        _wait_for(lambda: json.loads(sched_file.read_text() or "{}").get("address"), 10, "address")
        address = json.loads(sched_file.read_text())["address"]
        start(
            "worker",
            address,
            "--nworkers",
            "2",
            "--nthreads",
            "1",
            "--no-dashboard",
            "--local-directory",
            str(tmp),
        )
        with Client(address, timeout="10s") as client:
            client.wait_for_workers(2, timeout=60)
        yield ExternalCluster(address, procs[1].pid)
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=5)


def sample_flight(samples, i, waypoints):
    """``(x0, plant)`` of Monte Carlo sample ``i`` built here from the drawn numbers (the
    documented sampling: factors on the mass and damping terms, start offsets, surge) for a
    one-by-one ``simulate`` call."""
    import numpy as np

    from auvopt.experiments.robustness import MISMATCH_PARAMETERS
    from auvopt.sim.simulate import initial_state
    from auvopt.vehicle import AUVParams

    base = AUVParams().to_dict()
    factors = dict(zip(MISMATCH_PARAMETERS, samples.factors[i], strict=True))
    plant = AUVParams(**{k: v * factors.get(k, 1.0) for k, v in base.items()})
    x0 = initial_state(np.asarray(waypoints, dtype=float))
    x0[0:3] += samples.position_error[i]
    x0[4] += samples.heading_error[i]
    x0[5] = samples.surge0[i]
    return x0, plant
