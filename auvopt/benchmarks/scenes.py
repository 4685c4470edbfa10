"""Large random-sphere scenes of a given obstacle count, for benchmarks and trials.

The scene of the issue's measurements: a 2 km x 2 km x 200 m space, ``n`` spheres of radius
2–8 m (uniform) at uniform random centres, safety margin 2 m, start (10, 10, 100) and goal
(1990, 1990, 100), 8 free waypoints.  Spheres whose inflated ball would contain the start or the
goal are moved (redrawn) so that every count gives a valid scenario.

``python -m auvopt.benchmarks.scenes N OUT.toml [--seed S]`` writes one as a scenario file.
"""

from __future__ import annotations

import argparse

import numpy as np

from auvopt.experiments.output import AtomicOutput
from auvopt.planning.scenario import Scenario, Sphere

__all__ = ["random_sphere_scene"]

SPACE_LOWER = (0.0, 0.0, 0.0)
SPACE_UPPER = (2000.0, 2000.0, 200.0)
START = (10.0, 10.0, 100.0)
GOAL = (1990.0, 1990.0, 100.0)
RADIUS = (2.0, 8.0)
MARGIN = 2.0


def random_sphere_scene(n_obstacles: int, seed: int = 0, n_waypoints: int = 8) -> Scenario:
    """The scene with ``n_obstacles`` random spheres (see the module docstring)."""
    if isinstance(n_obstacles, bool) or not isinstance(n_obstacles, int) or n_obstacles < 0:
        raise ValueError(f"n_obstacles = {n_obstacles!r}: must be an integer >= 0")
    rng = np.random.default_rng(seed)
    lo, hi = np.array(SPACE_LOWER), np.array(SPACE_UPPER)
    centres = rng.uniform(lo, hi, (n_obstacles, 3))
    radii = rng.uniform(*RADIUS, n_obstacles)
    ends = np.array([START, GOAL])
    while True:
        bad = (
            np.linalg.norm(centres[:, None] - ends[None], axis=-1) <= (radii + MARGIN)[:, None]
        ).any(axis=1)
        if not bad.any():
            break
        centres[bad] = rng.uniform(lo, hi, (int(bad.sum()), 3))
    return Scenario(
        name=f"spheres-{n_obstacles}",
        description=f"{n_obstacles} random spheres (seed {seed}), auvopt.benchmarks.scenes",
        lower=SPACE_LOWER,
        upper=SPACE_UPPER,
        start=START,
        goal=GOAL,
        n_waypoints=n_waypoints,
        safety_margin=MARGIN,
        spheres=tuple(Sphere(tuple(c), float(r)) for c, r in zip(centres, radii, strict=True)),
    )


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", type=int, help="number of spheres")
    ap.add_argument("out", help="scenario TOML file to write")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--waypoints", type=int, default=8)
    a = ap.parse_args(argv)
    scene = random_sphere_scene(a.n, a.seed, a.waypoints)
    with AtomicOutput() as out:
        out.write_text(a.out, scene.to_toml())


if __name__ == "__main__":
    main()
