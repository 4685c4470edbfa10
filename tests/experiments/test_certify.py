"""Certification of generated scenes, independent of the planners it judges."""

from __future__ import annotations

import ast
import inspect
import math
import subprocess
import sys

import numpy as np
import pytest
from helpers import polyline_angles

import auvopt.experiments.certify as certify_module
from auvopt.experiments.certify import (
    CertificationError,
    CertifySettings,
    certify,
    generate_certified,
    ompl_route,
)
from auvopt.planning.generate import SceneOptions, generate_scene
from auvopt.planning.problem import AUVPathProblem

FORBIDDEN = (
    "auvopt.algorithms",
    "auvopt.planning.roadmap",
    "auvopt.planning.sampling",
    "auvopt.planning.polish",
    "auvopt.experiments.runner",
    "auvopt.experiments.registry",
)
"""The planners (hybrid, its roadmap, RoadmapSampling, its polish) and what runs them."""


def _recheck(cert):
    """The certificate's path, evaluated afresh by the exact §4 check."""
    problem = AUVPathProblem(cert.scenario)
    assert cert.waypoints.shape == (cert.scenario.n_waypoints + 2, 3)
    np.testing.assert_array_equal(cert.waypoints[0], cert.scenario.start)
    np.testing.assert_array_equal(cert.waypoints[-1], cert.scenario.goal)
    return problem.report(problem.encode(cert.waypoints))


def test_the_certifier_imports_none_of_the_planners():
    tree = ast.parse(inspect.getsource(certify_module))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names.add(node.module or "")
            names |= {f"{node.module}.{a.name}" for a in node.names}
    assert "auvopt.planning.problem" in names  # the sanity of the walk itself
    bad = {n for n in names if n.startswith(FORBIDDEN) or n.endswith(("Hybrid", "RoadmapSampling"))}
    assert not bad, bad
    # and nothing it imports pulls them in: certify a scene in a fresh interpreter
    code = (
        "import sys\n"
        "from auvopt.experiments.certify import CertifySettings, generate_certified\n"
        "from auvopt.planning.generate import SceneOptions\n"
        "s = CertifySettings(use_witness=False)\n"
        "c = generate_certified(SceneOptions(kind='climb'), 2, s)\n"
        "assert c.certificate.method.startswith('ompl+slsqp'), c.certificate.method\n"
        f"print(sorted(m for m in sys.modules if m.startswith({FORBIDDEN!r})))\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


def test_gated_scene_is_certified_by_its_witness_at_once():
    c = generate_certified(SceneOptions(kind="maze"), 11)
    assert c.tries == 1 and c.certificate.method == "witness"
    assert c.scenario == generate_scene(SceneOptions(kind="maze"), 11).scenario
    assert _recheck(c.certificate).feasible


@pytest.mark.parametrize(
    ("options", "seed"),
    [
        (SceneOptions(kind="climb"), 1),
        (SceneOptions(kind="climb", difficulty=1.0), 4),
        (SceneOptions(kind="walls", walls=2, max_pitch_deg=22.0, waypoints=5), 3),
        (SceneOptions(kind="forest", difficulty=1.0), 5),
    ],
)
def test_without_the_witness_ompl_and_slsqp_certify_a_feasible_path(options, seed):
    settings = CertifySettings(use_witness=False)
    c = generate_certified(options, seed, settings)
    cert = c.certificate
    assert cert.method.startswith("ompl+slsqp seed ")
    rep = _recheck(cert)
    assert rep.feasible and cert.report.feasible and rep.F == pytest.approx(cert.report.F)
    sc = cert.scenario
    turn, pitch = polyline_angles(cert.waypoints)
    assert turn <= math.degrees(sc.max_turn) + 1e-6 and pitch <= math.degrees(sc.max_pitch) + 1e-6
    # the path had to leave the straight line (except, possibly, in a forest)
    line = np.linspace(sc.start_array, sc.goal_array, sc.n_waypoints + 2)
    p = AUVPathProblem(sc)
    if options.kind != "forest":
        assert not p.report(p.encode(line)).feasible


def test_ompl_route_keeps_every_motion_within_the_pitch_slack_and_free():
    sc = generate_scene(SceneOptions(kind="climb"), 6).scenario
    problem = AUVPathProblem(sc)
    settings = CertifySettings(pitch_slack=0.8)
    route = ompl_route(problem, 1, settings)
    assert route is not None and len(route) >= 3  # a climb cannot be one straight motion
    d = np.diff(route, axis=0)
    pitch = np.degrees(np.arctan2(np.abs(d[:, 2]), np.hypot(d[:, 0], d[:, 1])))
    assert pitch.max() <= 0.8 * math.degrees(sc.max_pitch) + 1e-9
    assert np.all(problem.segment_inside_length(route[:-1], route[1:]) == 0)


def test_certification_is_reproducible():
    settings = CertifySettings(use_witness=False, seeds=(2,))
    sc = generate_scene(SceneOptions(kind="mix"), 8).scenario
    a, b = certify(sc, None, settings), certify(sc, None, settings)
    assert a is not None and b is not None
    np.testing.assert_array_equal(a.waypoints, b.waypoints)


def test_unsolvable_scene_raises_a_clear_error_after_the_allowed_tries():
    # a wall blocks the line and no turn above 1 degree is allowed: no path exists, and the
    # witness (which turns by tens of degrees) is rejected by the exact check
    opts = SceneOptions(kind="walls", difficulty=0.0, max_turn_deg=1.0)
    scene = generate_scene(opts, 4)
    settings = CertifySettings(seeds=(1,), max_tries=2, time_limit=0.5)
    assert certify(scene.scenario, scene.witness, settings) is None
    with pytest.raises(CertificationError, match=r"walls scene, seed 4: none of 2 attempts"):
        generate_certified(opts, 4, settings)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"time_limit": 0}, "time_limit"),
        ({"pitch_slack": 1.5}, "pitch_slack"),
        ({"clearance": -1}, "clearance"),
        ({"max_iter": 0}, "max_iter"),
        ({"seeds": ()}, "seeds"),
        ({"seeds": (1, -2)}, "seeds"),
        ({"max_tries": 0}, "max_tries"),
        ({"use_witness": 1}, "use_witness"),
    ],
)
def test_bad_settings_name_the_field(kwargs, key):
    with pytest.raises(ValueError, match=f"certify: {key} = "):
        CertifySettings(**kwargs)
