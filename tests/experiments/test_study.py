"""Parameter studies on dask.distributed (§11): local and external clusters give the
rows of a synchronous run, a killed worker costs no row, resume skips finished rows, a bad grid
fails before any submission, and ``auvopt study`` writes the CSV."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import pytest
from helpers import auvopt

from auvopt.experiments import study as study_mod
from auvopt.experiments.runner import Budget
from auvopt.experiments.study import (
    RESULT_COLUMNS,
    SEED_BASE,
    StudyFailedError,
    grid_settings,
    parse_grid,
    parse_value,
    read_rows,
    study,
    summary_table,
)

pytest.importorskip("distributed")

EVALS = 400
POP = 20
GRID = {"k_max": [5, 10]}
RUNS = 2


def _settings(grid=GRID):
    return grid_settings("improved-spso", grid)


def _by_key(rows):
    return {(r["scenario"], r["k_max"], r["seed"]): r["fitness"] for r in rows}


def _grid_study(out, **scheduling):
    """The study of :data:`GRID` on space1 (``RUNS`` runs of ``EVALS`` evaluations, ``POP``
    particles) written to ``out``, scheduled as ``scheduling`` says."""
    return study(
        "space1", _settings(), out, runs=RUNS, budget=Budget(n_evals=EVALS), pop_size=POP,
        **scheduling,
    )  # fmt: skip


@pytest.fixture(scope="module")
def sync_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("sync") / "sync.csv"
    res = _grid_study(out, scheduler="sync")
    assert res.n_submitted == len(GRID["k_max"]) * RUNS
    return _by_key(res.rows)


# --- values and grids ------------------------------------------------------------------------
def test_parse_value_types():
    assert parse_value("10") == 10 and isinstance(parse_value("10"), int)
    assert parse_value("0.25") == 0.25
    assert parse_value("1e3") == 1000.0
    assert parse_value("True") is True and parse_value("false") is False
    assert parse_value("none") is None
    assert parse_value(" stagnation ") == "stagnation"


def test_parse_grid_and_product():
    grid = parse_grid(["k_max=5,10", "sigma=0.1,0.2,0.3"])
    assert grid == {"k_max": [5, 10], "sigma": [0.1, 0.2, 0.3]}
    settings = grid_settings("improved-spso", grid)
    assert len(settings) == 6
    assert settings[0].params == {"k_max": 5, "sigma": 0.1}
    assert settings[-1].params == {"k_max": 10, "sigma": 0.3}
    for bad in ["k_max", "=1,2", "k_max=1,,2", "k_max="]:
        with pytest.raises(ValueError, match="--grid"):
            parse_grid([bad])
    with pytest.raises(ValueError, match="twice"):
        parse_grid(["k_max=1", "k_max=2"])


# --- bad grids fail before any submission ---------------------------------------------------
@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"kmax": [5]}, "unknown parameter 'kmax'"),
        ({"sigma": [0.1, -1.0]}, r"sigma=-1\.0 is invalid"),
        ({"k_max": [2.5]}, r"k_max=2\.5 is invalid"),
        ({"t_min": [1.5]}, r"t_min=1\.5 is invalid"),
        ({"pop_size": [1]}, r"pop_size=1 is invalid"),
        ({"mutation_trigger": ["sometimes"]}, "mutation_trigger='sometimes' is invalid"),
        ({"c1_min": [1.0], "c1_max": [0.9]}, "invalid combination"),
    ],
)
def test_bad_grid_fails_before_submission(tmp_path, monkeypatch, grid, message):
    submitted = []
    monkeypatch.setattr(study_mod, "_execute", lambda *a, **k: submitted.append(a))
    out = tmp_path / "bad.csv"
    with pytest.raises(ValueError, match=message):
        study(
            "space1",
            grid_settings("improved-spso", grid),
            out,
            runs=1,
            budget=Budget(n_evals=EVALS),
            scheduler="tcp://127.0.0.1:9",  # never contacted
        )
    assert submitted == []
    assert not out.exists()


def test_bad_study_arguments(tmp_path):
    for kwargs, message in [
        ({"runs": 0}, "runs"),
        ({"budget": Budget(n_evals=None, n_gen=5)}, "evaluations"),
        ({"pop_size": 1}, "pop_size"),
        ({"scheduler": 3}, "scheduler"),
    ]:
        with pytest.raises(ValueError, match=message):
            study("space1", _settings(), tmp_path / "x.csv", **kwargs)
    with pytest.raises(ValueError, match="unknown"):
        study("space1", grid_settings("no-such", {"k_max": [1]}), tmp_path / "x.csv")
    with pytest.raises(ValueError, match="identical"):
        study("space1", _settings({"k_max": [5, 5]}), tmp_path / "x.csv", scheduler="sync")
    assert not (tmp_path / "x.csv").exists()


# --- clusters give the synchronous rows -----------------------------------------------------
def _check_csv(path, n_rows):
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    assert header == ["scenario", "algorithm", "k_max", "pop_size", *RESULT_COLUMNS]
    rows = read_rows(path)
    assert len(rows) == n_rows
    assert sorted({r["seed"] for r in rows}) == [SEED_BASE + r for r in range(RUNS)]
    assert all(r["n_evals"] == EVALS and r["max_evals"] == EVALS for r in rows)
    assert all(r["pop_size"] == POP for r in rows)
    return rows


def test_local_cluster_matches_sync(tmp_path, sync_rows):
    out = tmp_path / "local.csv"
    res = _grid_study(out, n_workers=2)
    _check_csv(out, len(sync_rows))
    assert _by_key(res.rows) == sync_rows  # fitness compared exactly
    assert len(res.summary) == 2
    assert {s["runs"] for s in res.summary} == {RUNS}
    table = summary_table(res)
    assert "mean F" in table and "feasible" in table and table.count("\n") == 4


def test_external_cluster_matches_sync(tmp_path, external_cluster, sync_rows):
    out = tmp_path / "external.csv"
    res = _grid_study(out, scheduler=external_cluster.address)
    _check_csv(out, len(sync_rows))
    assert _by_key(res.rows) == sync_rows


def test_killed_worker_costs_no_row(tmp_path, external_cluster):
    """Kill a busy worker process as soon as the first row arrives; every row still appears,
    each equal to its synchronous run."""
    grid = {"k_max": [5, 10, 20]}
    budget = Budget(n_evals=4000)
    kill_a_worker, killed = external_cluster.worker_killer()

    out = tmp_path / "killed.csv"
    res = study(
        "space1",
        _settings(grid),
        out,
        runs=3,
        budget=budget,
        pop_size=POP,
        scheduler=external_cluster.address,
        on_row=kill_a_worker,
    )
    external_cluster.wait_for_workers(2)  # the nanny restarts it
    assert killed
    assert len(res.rows) == len(read_rows(out)) == 9
    ref = study(
        "space1",
        _settings(grid),
        tmp_path / "ref.csv",
        runs=3,
        budget=budget,
        pop_size=POP,
        scheduler="sync",
    )
    assert _by_key(res.rows) == _by_key(ref.rows)


# --- resume ----------------------------------------------------------------------------------
def test_resume_skips_finished_rows(tmp_path, sync_rows):
    out = tmp_path / "resume.csv"
    kwargs = dict(runs=RUNS, budget=Budget(n_evals=EVALS), pop_size=POP, scheduler="sync")
    first = study("space1", _settings(), out, **kwargs)
    assert first.n_submitted == 4 and first.n_skipped == 0
    complete = out.read_bytes()

    again = study("space1", _settings(), out, **kwargs)
    assert again.n_submitted == 0 and again.n_skipped == 4
    assert out.read_bytes() == complete
    assert _by_key(again.rows) == sync_rows

    # a crash: the last row lost, the one before torn mid-write
    lines = complete.decode().splitlines(keepends=True)
    out.write_text("".join(lines[:-2]) + lines[-2][:20], encoding="utf-8")
    resumed = study("space1", _settings(), out, **kwargs)
    assert resumed.n_submitted == 2 and resumed.n_skipped == 2
    assert _by_key(resumed.rows) == sync_rows
    assert len(read_rows(out)) == 4

    # more runs of the same settings: only the new seeds run
    more = study("space1", _settings(), out, **{**kwargs, "runs": RUNS + 1})
    assert more.n_submitted == 2 and more.n_skipped == 4
    assert len(more.rows) == 6


def test_failed_runs_keep_the_other_rows(tmp_path, monkeypatch, sync_rows):
    """A run that raises costs only its own row; running the study again retries just it."""
    real_plan = study_mod.plan

    def flaky_plan(scenario, algorithm, **kw):
        if kw["seed"] == SEED_BASE + 1 and kw["params"].get("k_max") == 10:
            raise RuntimeError("solver exploded")
        return real_plan(scenario, algorithm, **kw)

    out = tmp_path / "flaky.csv"
    kwargs = dict(runs=RUNS, budget=Budget(n_evals=EVALS), pop_size=POP, scheduler="sync")
    monkeypatch.setattr(study_mod, "plan", flaky_plan)
    with pytest.raises(StudyFailedError, match="1 of 4 runs failed.*solver exploded"):
        study("space1", _settings(), out, **kwargs)
    assert len(read_rows(out)) == 3
    monkeypatch.setattr(study_mod, "plan", real_plan)
    again = study("space1", _settings(), out, **kwargs)
    assert again.n_submitted == 1
    assert _by_key(again.rows) == sync_rows


def test_resume_refuses_other_columns(tmp_path):
    out = tmp_path / "other.csv"
    out.write_text("a,b\n1,2\n", encoding="utf-8")
    with pytest.raises(ValueError, match="columns"):
        study("space1", _settings(), out, runs=1, budget=Budget(n_evals=EVALS), scheduler="sync")
    assert out.read_text(encoding="utf-8") == "a,b\n1,2\n"


# --- the command line ------------------------------------------------------------------------
def test_cli_study_writes_csv(tmp_path, sync_rows):
    out = tmp_path / "cli.csv"
    proc = auvopt(
        "study",
        "space1",
        "--algorithm",
        "improved-spso",
        "--grid",
        "k_max=5,10",
        "--runs",
        str(RUNS),
        "--evals",
        str(EVALS),
        "--pop",
        str(POP),
        "--out",
        str(out),
        cwd=tmp_path,
    )
    assert proc.returncode in (0, 3), proc.stderr  # 3: no run found a feasible path
    rows = _check_csv(out, 4)
    assert _by_key(rows) == sync_rows
    assert "mean F" in proc.stdout and "best setting" in proc.stdout


def test_cli_study_bad_grid_exit_2(tmp_path):
    out = tmp_path / "bad.csv"
    args = ["study", "space1", "--algorithm", "improved-spso", "--runs", "1", "--out", str(out)]
    proc = auvopt(*args, "--grid", "sigma=0.1,-2", cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0
    assert "sigma=-2" in proc.stderr
    proc = auvopt(*args, "--grid", "nope=1", cwd=tmp_path)
    assert proc.returncode == 2 and "'nope'" in proc.stderr
    assert not Path(out).exists()


def test_hybrid_study_on_a_two_thread_worker_matches_sync(tmp_path):
    """A dask worker runs several threads by default; two hybrid runs polishing at once on one
    worker process must neither crash it (the worker keeps its pid: no restart) nor change a
    row."""
    from distributed import Client, LocalCluster

    settings = grid_settings("hybrid", {"polish_rounds": [2, 3]})
    kwargs = dict(runs=2, budget=Budget(n_evals=1500), pop_size=POP)
    ref = study("space1", settings, tmp_path / "sync.csv", scheduler="sync", **kwargs)
    with (
        LocalCluster(n_workers=1, threads_per_worker=2, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):
        pids = client.run(os.getpid)
        res = study("space1", settings, tmp_path / "threads.csv", scheduler=client, **kwargs)
        assert client.run(os.getpid) == pids
    assert len(res.rows) == 4

    def key(rows):
        return {(r["polish_rounds"], r["seed"]): r["fitness"] for r in rows}

    assert key(res.rows) == key(ref.rows)
