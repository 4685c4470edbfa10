"""Certification of generated scenes."""

from __future__ import annotations

import numpy as np
import pytest

from auvopt.experiments.certify import (
    CertificationError,
    CertifySettings,
    certify,
    generate_certified,
)
from auvopt.planning.generate import SceneOptions, generate_scene
from auvopt.planning.problem import AUVPathProblem


def _recheck(cert):
    """The certificate's path, evaluated afresh by the exact §4 check."""
    problem = AUVPathProblem(cert.scenario)
    assert cert.waypoints.shape == (cert.scenario.n_waypoints + 2, 3)
    np.testing.assert_array_equal(cert.waypoints[0], cert.scenario.start)
    np.testing.assert_array_equal(cert.waypoints[-1], cert.scenario.goal)
    return problem.report(problem.encode(cert.waypoints))


def test_gated_scene_is_certified_by_its_witness_at_once():
    c = generate_certified(SceneOptions(kind="maze"), 11)
    assert c.tries == 1 and c.certificate.method == "witness"
    assert c.scenario == generate_scene(SceneOptions(kind="maze"), 11).scenario
    assert _recheck(c.certificate).feasible


def test_without_the_witness_a_planner_run_certifies():
    settings = CertifySettings(n_evals=6000, seeds=(1, 2), use_witness=False)
    c = generate_certified(SceneOptions(kind="walls", difficulty=0.0), 3, settings)
    assert c.certificate.method.startswith("hybrid seed ")
    assert "6000 evaluations" in c.certificate.method
    assert _recheck(c.certificate).feasible and c.certificate.report.feasible


def test_unsolvable_scene_raises_a_clear_error_after_the_allowed_tries():
    # a wall blocks the line and no turn above 1 degree is allowed: no path exists, and the
    # witness (which turns by tens of degrees) is rejected by the exact check
    opts = SceneOptions(kind="walls", difficulty=0.0, max_turn_deg=1.0)
    scene = generate_scene(opts, 4)
    settings = CertifySettings(n_evals=4000, seeds=(1,), max_tries=2)
    assert certify(scene.scenario, scene.witness, settings) is None
    with pytest.raises(CertificationError, match=r"walls scene, seed 4: none of 2 attempts"):
        generate_certified(opts, 4, settings)


@pytest.mark.parametrize(
    ("kwargs", "key"),
    [
        ({"algorithm": "nope"}, "algorithm"),
        ({"n_evals": 0}, "n_evals"),
        ({"seeds": ()}, "seeds"),
        ({"seeds": (1, -2)}, "seeds"),
        ({"max_tries": 0}, "max_tries"),
        ({"use_witness": 1}, "use_witness"),
    ],
)
def test_bad_settings_name_the_field(kwargs, key):
    with pytest.raises(ValueError, match=f"certify: {key} = "):
        CertifySettings(**kwargs)
