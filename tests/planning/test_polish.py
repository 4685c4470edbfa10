"""Tests of the CasADi/IPOPT polish and the hybrid planner."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pymoo.optimize import minimize

from auvopt import AUVPathProblem, Hybrid, ImprovedSPSO, PolishResult, polish
from auvopt.algorithms.hybrid import line_starts
from auvopt.planning.polish import nlp_constraints, polish_eval_cap

SCENARIOS = ("space1", "narrow")


@pytest.fixture(scope="module")
def problems():
    return {name: AUVPathProblem(name) for name in (*SCENARIOS, "forest")}


@pytest.fixture(scope="module")
def polished(problems):
    """The polish of the first straight-line start on each scenario (feasible, near-optimal)."""
    out = {}
    for name, p in problems.items():
        r = polish(p, line_starts(p, 1)[0])
        assert r.improved and r.report.feasible
        out[name] = r
    return out


def _inside_obstacle(problem, x, samples=4000):
    """Dense sampling of the polyline: is any sample inside an inflated obstacle?"""
    W = problem.decode(x)
    t = np.linspace(0.0, 1.0, samples)[:, None, None]
    P = (W[:-1][None] + t * (W[1:] - W[:-1])[None]).reshape(-1, 3)
    (c, r), (lo, hi) = problem.obstacles.spheres, problem.obstacles.boxes
    in_sphere = (np.linalg.norm(P[:, None] - c[None], axis=-1) < r).any()
    in_box = ((P[:, None] > lo) & (P[:, None] < hi)).all(axis=-1).any()
    return bool(in_sphere or in_box)


def _check_not_worse(problem, x, res: PolishResult):
    before = problem.report(x)
    assert res.input_report == before
    assert res.report == problem.report(res.x)
    assert res.n_evals <= polish_eval_cap(3)
    if res.improved:
        assert res.report.feasible
        assert res.report.F < before.F
        assert np.all(res.x >= problem.xl) and np.all(res.x <= problem.xu)
        assert not _inside_obstacle(problem, res.x)
    else:
        np.testing.assert_array_equal(res.x, x)
        assert res.report == before


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    name=st.sampled_from(SCENARIOS),
    seed=st.integers(0, 2**31 - 1),
    kind=st.sampled_from(["uniform", "near-line", "near-optimum"]),
    scale=st.floats(0.5, 40.0),
)
def test_polish_never_returns_worse_or_infeasible(problems, polished, name, seed, kind, scale):
    p = problems[name]
    rng = np.random.default_rng(seed)
    if kind == "uniform":
        x = rng.uniform(p.xl, p.xu)
    else:
        base = line_starts(p, 1)[0] if kind == "near-line" else polished[name].x
        x = np.clip(base + rng.normal(0.0, scale, p.n_var), p.xl, p.xu)
    _check_not_worse(p, x, polish(p, x))


@pytest.mark.parametrize("name", ["space1", "narrow", "forest"])
def test_nlp_constraints_agree_with_exact_collision_measure(problems, polished, name):
    p, r = problems[name], polished[name]
    g, lbg, ubg = nlp_constraints(p, r.x)
    assert np.all(g >= lbg - 1e-9) and np.all(g <= ubg + 1e-9)
    assert r.report.V_O == 0.0 and r.report.V == 0.0
    assert r.report.clearance > 0.0
    assert not _inside_obstacle(p, r.x)


@pytest.fixture(scope="module")
def clear_paths(problems):
    """Polished paths kept 3 m and 0.05 rad inside the limits (so perturbations often stay so)."""
    out = {}
    for name, p in problems.items():
        r = polish(p, line_starts(p, 1)[0], obstacle_slack=3.0, angle_slack=0.05)
        assert r.improved and r.report.clearance >= 3.0 - 1e-6
        out[name] = r.x
    return out


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(name=st.sampled_from(["space1", "narrow", "forest"]), seed=st.integers(0, 2**31 - 1))
def test_nlp_constraints_are_conservative(problems, clear_paths, name, seed):
    """Wherever the NLP's constraints hold, the exact §4 evaluation finds no violation."""
    p = problems[name]
    rng = np.random.default_rng(seed)
    x = np.clip(clear_paths[name] + rng.normal(0.0, rng.uniform(0.01, 3.0), p.n_var), p.xl, p.xu)
    g, lbg, ubg = nlp_constraints(p, x)
    if np.all(g >= lbg) and np.all(g <= ubg):
        rep = p.report(x)
        assert rep.V == 0.0
        assert not _inside_obstacle(p, x)


def test_polish_improves_a_wiggly_feasible_space1_path(problems):
    """A short ImprovedSPSO run (seed 1) leaves a feasible, wiggly path; the polish shortens it."""
    p = problems["space1"]
    raw = minimize(p, ImprovedSPSO(pop_size=40), ("n_evals", 4000), seed=1)
    before = p.report(raw.X)
    assert before.feasible
    res = polish(p, raw.X)
    assert res.improved and res.report.feasible
    assert res.report.F < before.F - 1e-3
    assert not _inside_obstacle(p, res.x)


def test_polish_is_deterministic(problems):
    p = problems["narrow"]
    x = line_starts(p, 2)[1]
    a, b = polish(p, x), polish(p, x)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.report == b.report and a.nlp_iterations == b.nlp_iterations


def test_polish_rejects_bad_input(problems):
    p = problems["space1"]
    with pytest.raises(ValueError):
        polish(p, np.zeros(p.n_var + 1))
    with pytest.raises(ValueError):
        polish(p, np.full(p.n_var, np.nan))
    with pytest.raises(ValueError):
        polish(p, line_starts(p, 1)[0], rounds=0)
    with pytest.raises(ValueError):
        polish(p, line_starts(p, 1)[0], obstacle_slack=-1.0)
    with pytest.raises(ValueError):
        polish("space1", line_starts(p, 1)[0])
    with pytest.raises(ValueError, match="hessian"):
        polish(p, line_starts(p, 1)[0], hessian="bfgs")


@pytest.mark.parametrize("name", ["space1", "forest"])
def test_limited_memory_polish_evaluates_no_hessian_and_lands_near_the_exact_one(problems, name):
    """IPOPT's L-BFGS Hessian: no Hessian call (so no Hessian work in the currency), a path as
    safe as always (dense sampling), within 0.5 % of the exact-Hessian polish's fitness."""
    p = problems[name]
    x = line_starts(p, 1)[0]
    exact, lbfgs = polish(p, x, hessian="exact"), polish(p, x, hessian="limited-memory")
    _check_not_worse(p, x, lbfgs)
    assert lbfgs.improved
    assert lbfgs.nlp_calls["n_call_nlp_hess_l"] == 0 < exact.nlp_calls["n_call_nlp_hess_l"]
    n_var = p.n_var
    assert lbfgs.nlp_evals == max(
        lbfgs.nlp_calls["n_call_nlp_f"], lbfgs.nlp_calls["n_call_nlp_g"]
    ) + (n_var + 1) * max(lbfgs.nlp_calls["n_call_nlp_grad_f"], lbfgs.nlp_calls["n_call_nlp_jac_g"])
    assert abs(lbfgs.report.F / exact.report.F - 1) < 5e-3


def test_polish_of_a_corridor_problem_stays_in_its_encoding():
    """The NLP works on waypoints; on a corridor problem the corridor's offset bounds are its
    constraints, so the result is an exactly representable, better, feasible offset vector."""
    p = AUVPathProblem("space2", encoding="corridor")
    raw = minimize(p, ImprovedSPSO(pop_size=40), ("n_evals", 4000), seed=1)
    assert p.report(raw.X).feasible
    res = polish(p, raw.X)
    _check_not_worse(p, raw.X, res)
    assert res.improved and res.report.F < p.report(raw.X).F - 1e-3
    # representable without clipping: encoding the decoded path gives the offsets back
    np.testing.assert_allclose(p.encode(p.decode(res.x)), res.x, atol=1e-9)
    # the same path judged in the absolute encoding
    flat = p.absolute()
    assert flat.report(p.decode(res.x)[1:-1].ravel()).F == pytest.approx(res.report.F, rel=1e-12)


def test_line_starts_are_the_same_paths_in_every_encoding():
    a = AUVPathProblem("space2")
    c = AUVPathProblem("space2", encoding="corridor")
    Wa = a.decode_population(line_starts(a, 3))
    Wc = c.decode_population(line_starts(c, 3))
    np.testing.assert_allclose(Wc, Wa, atol=1e-9)


def test_hybrid_budget_result_and_seed_reproduce(problems):
    p = problems["space1"]
    # the budget counts the NLP's work too: 20,000 leaves the polish 10,000
    a = minimize(p, Hybrid(), ("n_evals", 20000), seed=3)
    b = minimize(p, Hybrid(), ("n_evals", 20000), seed=3)
    np.testing.assert_array_equal(a.X, b.X)
    assert a.F[0] == b.F[0]
    assert a.algorithm.evaluator.n_eval <= 20000
    rep = p.report(a.X)
    assert rep.feasible and rep.F == pytest.approx(a.F[0], abs=0.0)
    assert a.F[0] <= a.algorithm.data["raw_F"]


def test_hybrid_rejects_bad_parameters():
    with pytest.raises(ValueError):
        Hybrid(n_polish=0)
    with pytest.raises(TypeError):
        Hybrid(n_polsh=2)
    with pytest.raises(ValueError):
        Hybrid(algorithm=ImprovedSPSO(), pop_size=20)
    assert Hybrid(pop_size=20).algorithm.pop_size == 20


def test_polish_keeps_waypoints_off_the_faces_of_the_space(problems):
    """A path that runs along the seabed (z = 100 m) comes back at least the safety margin
    (5 m) inside the space, so the tracked vehicle cannot breach it (§9)."""
    p = problems["space1"]
    x = line_starts(p, 1)[0].reshape(-1, 3)
    x[:, 2] = 100.0  # on the seabed, under every obstacle but the boxes
    res = polish(p, x.reshape(-1))
    assert res.improved and res.report.feasible
    margin = p.scenario.safety_margin
    assert np.all(res.x >= p.xl + margin - 1e-6) and np.all(res.x <= p.xu - margin + 1e-6)
    free = polish(p, x.reshape(-1), boundary_margin=0.0)
    assert free.report.F <= res.report.F + 1e-9  # the margin costs fitness, never gains it
    with pytest.raises(ValueError, match="boundary_margin"):
        polish(p, x.reshape(-1), boundary_margin=-1.0)


def test_hybrid_display_and_history_come_from_the_swarm(problems, capsys):
    p = problems["space1"]
    res = minimize(p, Hybrid(), ("n_evals", 4000), seed=1, save_history=True, verbose=True)
    out = capsys.readouterr().out
    assert "mutations" in out and "c2" in out  # ImprovedSPSO's display columns
    polish_line = next(line for line in out.splitlines() if line.startswith("polish:"))
    assert f"{res.algorithm.data['polish_work']} equivalent evaluations" in polish_line
    n_gen = sum(1 for line in out.splitlines() if line.strip()[:1].isdigit())
    # one snapshot per swarm generation (1,000 evaluations less the roadmap's, 40 a generation)
    swarm = 1000 - res.algorithm.data["roadmap_evals"]
    assert len(res.history) == n_gen >= swarm // 40 - 1 >= 5
    assert res.F[0] <= min(h.opt[0].F[0] for h in res.history)  # the polish never loses


_THREADED_POLISH = """
import json
from concurrent.futures import ThreadPoolExecutor
from auvopt import AUVPathProblem, polish
from auvopt.algorithms.hybrid import line_starts
p = AUVPathProblem("space1")
starts = line_starts(p, 4)
serial = [polish(p, x) for x in starts]  # warms this thread's NLP cache
with ThreadPoolExecutor(4) as ex:
    for _ in range(3):
        threaded = list(ex.map(lambda x: polish(p, x), starts))
        assert all(
            (a.x == b.x).all() and a.nlp_iterations == b.nlp_iterations
            for a, b in zip(serial, threaded)
        ), "threaded polish differs from the serial one"
print(json.dumps([r.x.tolist() for r in threaded]))
"""


def test_four_threads_polishing_at_once_give_the_serial_results(problems):
    """CasADi releases the GIL inside IPOPT: 4 threads polishing space1 at once (after a serial
    polish built the NLP) must neither crash (a shared solver segfaults, exit 139) nor differ
    from the serial results.  In a subprocess, so that a crash is a failure, not the end of the
    test session."""
    import json
    import subprocess
    import sys

    run = subprocess.run(
        [sys.executable, "-c", _THREADED_POLISH], capture_output=True, text=True, timeout=600
    )
    assert run.returncode == 0, f"exit {run.returncode}: {run.stderr[-2000:]}"
    p = problems["space1"]
    expected = [polish(p, x).x for x in line_starts(p, 4)]
    np.testing.assert_array_equal(np.array(json.loads(run.stdout)), np.array(expected))
