"""Certified generated scenes: every scene written is proved solvable.

A scene is *certified* when a path is found that passes the exact §4 check
(:meth:`AUVPathProblem.report` ``.feasible``: no length inside any inflated obstacle, every turn
within ``max_turn_deg``, every pitch within ``max_pitch_deg``). Two ways, in this order:

1. the generator's witness route through the gates (:attr:`GeneratedScene.witness`), when
   :attr:`CertifySettings.use_witness` and the scene has one;
2. long runs of a planner, by default the project's default planner, through the runner's public
   :func:`~auvopt.experiments.runner.plan` (``CertifySettings.n_evals`` evaluations, one run per
   seed of ``CertifySettings.seeds``, stopping at the first feasible run).

:func:`generate_certified` draws attempt 0, 1, ... of ``(options, seed)``
(:func:`~auvopt.planning.generate.generate_scene`) until one is certified, at most
``max_tries`` attempts, else raises :class:`CertificationError`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from auvopt.experiments.registry import ALGORITHMS, DEFAULT_ALGORITHM
from auvopt.experiments.runner import Budget, plan
from auvopt.planning.generate import GeneratedScene, SceneOptions, generate_scene
from auvopt.planning.problem import AUVPathProblem, PathReport
from auvopt.planning.scenario import Scenario

__all__ = [
    "Certificate",
    "CertificationError",
    "CertifiedScene",
    "CertifySettings",
    "certify",
    "generate_certified",
]


class CertificationError(RuntimeError):
    """No attempt of a generated scene could be certified solvable within the allowed tries."""


def _int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


@dataclass(frozen=True)
class CertifySettings:
    """How a scene is certified (validated on construction; ``ValueError`` naming the field).

    Attributes
    ----------
    algorithm
        Planner of the long runs, a name of :data:`auvopt.experiments.registry.ALGORITHMS`
        (default: the default planner, ``hybrid``).
    n_evals
        Evaluations per long run (default 30 000, three times ``auvopt plan``'s default).
    seeds
        One long run per seed, in order, until one is feasible (default 1, 2, 3).
    max_tries
        Attempts (sub-seeds) of :func:`generate_certified` before it gives up (default 5).
    use_witness
        Accept the generator's witness route when it is feasible (default True); False: only a
        planner's path certifies.
    """

    algorithm: str = DEFAULT_ALGORITHM
    n_evals: int = 30_000
    seeds: tuple[int, ...] = (1, 2, 3)
    max_tries: int = 5
    use_witness: bool = True

    def __post_init__(self):
        if self.algorithm not in ALGORITHMS:
            raise ValueError(
                f"certify: algorithm = {self.algorithm!r} is unknown "
                f"(known: {', '.join(ALGORITHMS)})"
            )
        for key in ("n_evals", "max_tries"):
            v = getattr(self, key)
            if not _int(v) or v < 1:
                raise ValueError(f"certify: {key} = {v!r} must be an integer >= 1")
        seeds = tuple(self.seeds)
        if not seeds or not all(_int(s) and s >= 0 for s in seeds):
            raise ValueError(f"certify: seeds = {self.seeds!r} must be one or more integers >= 0")
        object.__setattr__(self, "seeds", seeds)
        if not isinstance(self.use_witness, bool):
            raise ValueError(f"certify: use_witness = {self.use_witness!r} must be True or False")


@dataclass(frozen=True)
class Certificate:
    """The feasible path that certifies a scenario, and how it was found."""

    scenario: Scenario
    method: str
    """``"witness"`` or ``"<algorithm> seed <s>, <E> evaluations"``."""
    waypoints: np.ndarray = field(repr=False)
    """``(n + 2, 3)``, start and goal included."""
    report: PathReport
    """The exact §4 evaluation of the path (``report.feasible`` is True)."""
    time_s: float
    """Time spent certifying (s)."""


@dataclass(frozen=True)
class CertifiedScene:
    """A generated scene that is certified, the certificate and the attempts it took."""

    scene: GeneratedScene
    certificate: Certificate
    tries: int

    @property
    def scenario(self) -> Scenario:
        return self.scene.scenario


def certify(
    scenario: Scenario, witness=None, settings: CertifySettings | None = None
) -> Certificate | None:
    """The first feasible path of: ``witness`` (if given and allowed), then the long planner
    runs of ``settings``; None when none is feasible."""
    settings = settings or CertifySettings()
    t0 = time.perf_counter()
    problem = AUVPathProblem(scenario)
    if settings.use_witness and witness is not None:
        W = np.asarray(witness, dtype=float)
        rep = problem.report(problem.encode(W))
        if rep.feasible:
            return Certificate(scenario, "witness", W, rep, time.perf_counter() - t0)
    for seed in settings.seeds:
        run = plan(scenario, settings.algorithm, budget=Budget(n_evals=settings.n_evals), seed=seed)
        if run.report.feasible:
            how = f"{settings.algorithm} seed {seed}, {settings.n_evals} evaluations"
            return Certificate(scenario, how, run.waypoints, run.report, time.perf_counter() - t0)
    return None


def generate_certified(
    options: SceneOptions, seed: int, settings: CertifySettings | None = None
) -> CertifiedScene:
    """Generate ``(options, seed)``, retrying with the next attempt (sub-seed) until certified.

    Raises :class:`CertificationError` after ``settings.max_tries`` uncertified attempts.
    """
    settings = settings or CertifySettings()
    for attempt in range(settings.max_tries):
        scene = generate_scene(options, seed, attempt)
        cert = certify(scene.scenario, scene.witness, settings)
        if cert is not None:
            return CertifiedScene(scene, cert, attempt + 1)
    how = ("the witness route and " if settings.use_witness else "") + (
        f"{settings.algorithm} runs of {settings.n_evals} evaluations (seeds "
        f"{', '.join(map(str, settings.seeds))})"
    )
    raise CertificationError(
        f"{options.kind} scene, seed {seed}: none of {settings.max_tries} attempts was certified "
        f"solvable ({how} found no feasible path); try another seed, a lower difficulty or "
        "more waypoints"
    )
