"""Memory stays bounded on a 100,000-obstacle scene.

Run in a fresh interpreter, measured with ``resource.getrusage`` (peak resident set): the grid
evaluation of a population, the planned-path clearance and the flown-path clearance of a
20,000-sample trajectory.  A dense (samples x obstacles x 3) float array alone would be
20,000 x 100,000 x 24 B = 48 GB; the bound below is what the structures need:

- the scene: 100,000 ``Sphere`` objects and their TOML text, about 60 MB;
- the grid: at most ``MAX_CELLS_PER_OBSTACLE`` = 16 cells per obstacle (8 B each, 13 MB), its
  AABB items (4 B index each; here about 8 per obstacle, 3 MB) and the inside length's centre tier
  (36 B per obstacle, 4 MB; measured 11 MB in all; a second grid over the non-inflated obstacles
  for the flown path is as large);
- query workspaces of O(obstacles) and the inputs, a few MB.

So about 200 MB above the interpreter with numpy, numba and pymoo loaded; the test allows 600 MB.
"""

import json
import subprocess
import sys

SCRIPT = r"""
import json, resource
import numpy as np
from auvopt.planning.problem import AUVPathProblem
from auvopt.sim.simulate import obstacle_clearance
from auvopt.benchmarks.scenes import random_sphere_scene
p0 = AUVPathProblem("space1")
p0.terms(np.tile((p0.xl + p0.xu) / 2, (4, 1)))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
sc = random_sphere_scene(100_000)
p = AUVPathProblem(sc)
X = np.random.default_rng(0).uniform(p.xl, p.xu, (4096, p.n_var))
inside = p.terms(X)["V_O"]
clear = p.clearances(X[:64])
t = np.linspace(0.0, 1.0, 20_000)[:, None]
track = sc.start_array + t * (sc.goal_array - sc.start_array)
flown = obstacle_clearance(track, sc)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"base_kb": base, "peak_kb": peak, "grid": p.broadphase,
                  "n_inside": int((inside > 0).sum()), "clear": float(clear.min()),
                  "flown": flown, "grid_bytes": p.grid.nbytes}))
"""


def test_peak_memory_on_100k_obstacles_is_bounded():
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True, timeout=600
    )
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["grid"] == "grid"
    assert r["n_inside"] > 0  # the random paths do cross obstacles: real work was done
    assert r["flown"] < 1000.0 and r["clear"] >= 0.0
    assert r["grid_bytes"] < 120e6
    grown_mb = (r["peak_kb"] - r["base_kb"]) / 1024
    assert grown_mb < 600, f"peak grew by {grown_mb:.0f} MB"
