"""The energy-time trade-off of a crossing of a double gyre (docs/guide/currents.md).

``python -m auvopt.experiments.flow_figures [OUT.png]`` plans a west-to-east crossing of a
steady double gyre (Shadden et al. 2005's stream function, sampled on a grid; the vehicle's
1.5 m/s against a current of up to 1.2 m/s): the time-optimal trajectory, the energy-optimal one,
and the least-energy trajectories under arrival-time budgets between the two (each a Zermelo
polish, :mod:`auvopt.planning.zermelo`, from the flow lattice's route).  It draws the energy
against the time, and the trajectories over the current, into one PNG.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from auvopt.planning.current import CurrentField
from auvopt.planning.flow_lattice import lattice_path
from auvopt.planning.problem import AUVPathProblem
from auvopt.planning.scenario import Scenario
from auvopt.planning.zermelo import zermelo_polish
from auvopt.vehicle.energy import EnergyParams

__all__ = [
    "double_gyre_scenario",
    "measure",
    "moving_vortex_scenario",
    "tradeoff",
    "tradeoff_figure",
]

DEFAULT_OUT = Path("docs/figures/flow_tradeoff.png")


def _open_water(name, description, upper, start, goal, field) -> Scenario:
    """A scene of open water from the origin to ``upper`` (m) over the current ``field``, 16
    waypoints from ``start`` to ``goal`` (m), no margin."""
    return Scenario(name, (0.0, 0.0, 0.0), upper, start, goal, 16, description=description,
                    current=field)  # fmt: skip


def double_gyre_scenario(amplitude: float = 1.2, n: int = 61) -> Scenario:
    """A 2 km x 1 km x 20 m box over a steady double gyre, start and goal on its long axis."""
    x, y = np.linspace(0, 1000, n), np.linspace(0, 2000, 2 * n - 1)
    X, Y = np.meshgrid(x, y, indexing="ij")
    # stream function psi = A sin(pi y / 1 km) sin(pi x / 1 km) (m²/s scaled): u_N = -dpsi/dy...
    k = math.pi / 1000.0
    u_n = -amplitude * np.cos(k * Y) * np.sin(k * X)
    u_e = amplitude * np.sin(k * Y) * np.cos(k * X)
    values = np.stack([u_n, u_e, np.zeros_like(u_n)], axis=-1)
    field = CurrentField("grid", ("x", "y"), (x, y), values)
    return _open_water(
        "double_gyre",
        "A west-to-east crossing of a steady double gyre (two counter-rotating cells).",
        (1000.0, 2000.0, 20.0), (500.0, 50.0, 10.0), (500.0, 1950.0, 10.0), field,
    )  # fmt: skip


def moving_vortex_scenario(peak: float = 2.0, core: float = 150.0, n: int = 81) -> Scenario:
    """A Rankine-like vortex (peak speed ``peak`` m/s at the core radius ``core`` m, faster
    than the vehicle) drifting north-east across the line from start to goal (2 km, 3000 s)."""
    x, y, t = np.linspace(0, 2000, n), np.linspace(0, 2000, n), np.linspace(0, 3000, 31)
    X, Y, T = np.meshgrid(x, y, t, indexing="ij")
    cx, cy = 1300.0 - 0.25 * T, 500.0 + 0.25 * T  # the centre drifts north-west at 0.35 m/s
    dx, dy = X - cx, Y - cy
    r = np.hypot(dx, dy) + 1e-9
    speed = peak * np.where(r < core, r / core, core / r)
    u_n, u_e = -speed * dy / r, speed * dx / r  # counter-clockwise seen from above (NED)
    values = np.stack([u_n, u_e, np.zeros_like(u_n)], axis=-1)
    field = CurrentField("grid", ("x", "y", "t"), (x, y, t), values)
    return _open_water(
        "moving_vortex",
        "A translating vortex faster than the vehicle crosses the start-goal line.",
        (2000.0, 2000.0, 20.0), (200.0, 200.0, 10.0), (1800.0, 1800.0, 10.0), field,
    )  # fmt: skip


def measure(scenario: Scenario, fine: int = 161) -> dict:
    """The flow stage against a fine lattice (an upper bound on the optimum: 16 directions on a
    grid ``fine`` nodes wide), and the true travel time (the leg model walked in time) of the
    trajectory resampled into 5 ... 65 waypoints."""
    import time

    from auvopt.planning.flow_lattice import LatticeSettings
    from auvopt.planning.flow_plan import flow_plan
    from auvopt.planning.travel_time import travel_times
    from auvopt.planning.zermelo import resample

    problem = AUVPathProblem(scenario, objective="time")
    tic = time.perf_counter()
    fp = flow_plan(problem)
    wall = time.perf_counter() - tic
    ref = lattice_path(problem, settings=LatticeSettings(n_horizontal=fine))
    tr = fp.trajectory
    poly = {}
    for m in (5, 8, 16, 32, 65):
        T, V = travel_times(resample(tr.p, m)[None], scenario.current, problem.speed)
        poly[m] = float(T[0]) if V[0] == 0 else None
    return {
        "zermelo": tr.duration,
        "feasible": fp.feasible,
        "seed": fp.seed,
        "fine_lattice": ref.time,
        "plan_s": wall,
        "polyline": poly,
    }


def tradeoff(scenario: Scenario, energy: EnergyParams | None = None, n_budgets: int = 5):
    """``[(label, Trajectory)]``: time-optimal, budgets, energy-optimal (module docstring)."""
    energy = energy or EnergyParams()
    problem = AUVPathProblem(scenario, objective="time")
    route = lattice_path(problem)
    fast = zermelo_polish(scenario, route.waypoints, energy=energy)
    slow = zermelo_polish(scenario, fast.p, objective="energy", energy=energy)
    out = [("time-optimal", fast)]
    for T in np.linspace(fast.duration, slow.duration, n_budgets + 2)[1:-1]:
        out.append(
            (
                f"T <= {T:.0f} s",
                zermelo_polish(scenario, fast.p, objective="energy", energy=energy, max_duration=T),
            )
        )
    out.append(("energy-optimal", slow))
    return out


def tradeoff_figure(scenario: Scenario, results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.8))
    T = [r.duration for _, r in results]
    E = [r.energy / 1e3 for _, r in results]
    ax0.plot(T, E, "o-", color="0.4", label="least energy within a time budget")
    ax0.plot(T[0], E[0], "s", ms=10, color="tab:red", label="time-optimal")
    ax0.plot(T[-1], E[-1], "D", ms=10, color="tab:blue", label="energy-optimal")
    ax0.set_xlabel("travel time (s)")
    ax0.set_ylabel("energy (kJ)")
    ax0.set_title("Energy against time (Zermelo polish)")
    ax0.grid(alpha=0.3)
    ax0.legend()
    c = scenario.current
    x, y = c.axes
    step = max(1, len(x) // 15)
    V = c.values[::step, ::step]
    Y, X = np.meshgrid(y[::step], x[::step])
    ax1.quiver(Y, X, V[..., 1], V[..., 0], color="0.7", scale=25)
    cmap = plt.get_cmap("viridis")
    for i, (label, r) in enumerate(results):
        colour = cmap(i / max(1, len(results) - 1))
        mean_u = float(np.mean(r.speed))
        ax1.plot(r.p[:, 1], r.p[:, 0], color=colour, label=f"{label} (mean {mean_u:.2f} m/s)")
    ax1.set_xlabel("east y (m)")
    ax1.set_ylabel("north x (m)")
    ax1.set_title("Trajectories over the double gyre (arrows: current)")
    ax1.set_aspect("equal")
    ax1.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0]) if argv else DEFAULT_OUT
    scenario = double_gyre_scenario()
    results = tradeoff(scenario)
    for label, r in results:
        print(
            f"{label:16s} time {r.duration:8.1f} s  energy {r.energy / 1e3:8.2f} kJ  ok {r.success}"
        )
    out.parent.mkdir(parents=True, exist_ok=True)
    tradeoff_figure(scenario, results).savefig(out, dpi=110)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
