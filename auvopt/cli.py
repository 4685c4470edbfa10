"""The ``auvopt`` command line (§11): plan, track, compare, study, bench, scenario.

Exit status (one contract for every command, :func:`main`):

- 0 success;
- 2 bad input: an :class:`auvopt.errors.InputError` (a scenario, plan or results file, or an
  option, that cannot be accepted), one line on stderr naming the file, key and value;
- 3 the run completed but its result is not valid (no feasible path; a tracked path not verified);
- 1 anything else: a missing package, an operating-system error, or a defect of auvopt (one
  line on stderr; ``--debug`` prints the traceback too).

Every output file is written atomically (:class:`auvopt.experiments.output.AtomicOutput`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auvopt.errors import InputError, read_json_object
from auvopt.planning.defaults import DEFAULT_POP_SIZE

EXIT_OK, EXIT_ERROR, EXIT_BAD_INPUT, EXIT_INVALID = 0, 1, 2, 3


class BadInputError(InputError):
    """A command-line input that is not acceptable (exit status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one clear line, exit 2 (argparse would print the usage too)
        raise BadInputError(f"{self.prog}: {message}")


def _int_at_least(low: int):
    """An argparse type: an integer >= ``low``."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if v < low:
            raise argparse.ArgumentTypeError(f"{text!r} must be >= {low}")
        return v

    parse.__name__ = f"integer >= {low}"
    return parse


_positive_int = _int_at_least(1)


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (value > 0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number > 0")
    return value


_seed = _int_at_least(0)


def _depart_window(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        lo, hi = (float(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected T0,T1 (two numbers, s)") from None
    if not (0 <= lo <= hi < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 <= T0 <= T1 (s, finite)")
    return lo, hi


PLAN_EVALS = 40_000
"""Default budget of ``auvopt plan`` (equivalent evaluations): the default planner's polish
counts its NLP work, and needs about 20,000 on the shipped scenes."""


def _progress(total: int, desc: str):
    from tqdm import tqdm

    # disable=None: silent when stderr is not a terminal (CI, pipes, notebooks' subprocesses)
    return tqdm(total=total, desc=desc, unit="eval", disable=None, leave=False, file=sys.stderr)


def _budget(args):
    from auvopt.experiments.runner import Budget

    return Budget(n_evals=None, n_gen=args.gens) if args.gens else Budget(n_evals=args.evals)


def _param_value(text: str):
    """``--param`` value: a Python literal (number, True/False/None, quoted string, tuple), or
    the text itself (``topology=ring``); ``true``/``false`` as booleans."""
    import ast

    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return ast.literal_eval(text.strip())
    except (ValueError, SyntaxError):
        return text.strip()


def parse_params(items, names: list[str]) -> dict[str, dict]:
    """``--param [ALGORITHM:]KEY=VALUE`` items -> ``{algorithm: {key: value}}``: without a
    prefix, for every algorithm in ``names``."""
    out: dict[str, dict] = {}
    for item in items or []:
        head, eq, value = item.partition("=")
        if not eq or not head.strip():
            raise BadInputError(f"--param {item!r}: expected KEY=VALUE or ALGORITHM:KEY=VALUE")
        algo, colon, key = head.rpartition(":")
        targets = [algo.strip()] if colon else names
        for name in targets:
            if name not in names:
                raise BadInputError(f"--param {item!r}: {name!r} is not an algorithm of this run")
            out.setdefault(name, {})[key.strip()] = _param_value(value)
    return out


def _budget_evals(budget, pop: int) -> int:
    return budget.n_evals if budget.n_evals is not None else budget.n_gen * pop


def _add_no_figures(p) -> None:
    p.add_argument(
        "--no-figures",
        dest="figures",
        action="store_false",
        help="write the JSON only, no PNG figures (batch work)",
    )


# --- plan --------------------------------------------------------------------------------------
def _stages_line(record: dict) -> str:
    """One line: the work of each stage (equivalent evaluations, by round) and which found the
    returned path."""
    parts = [f"{st['stage']} {st['evals']:,}" for st in record["stages"]]
    rounds = 1 + max(st["round"] for st in record["stages"])
    f = record.get("found_by") or {}
    found = (
        f"; returned path from round {f.get('round')}'s {f.get('stage')} "
        f"of a {f.get('start')} start"
    )
    return (
        f"stages ({rounds} round{'s' if rounds > 1 else ''}): "
        + ", ".join(parts)
        + (found if f else "")
    )


def cmd_plan(args) -> int:
    from auvopt.experiments.output import AtomicOutput
    from auvopt.experiments.plan_figures import convergence_figure, paths_figure
    from auvopt.experiments.runner import plan
    from auvopt.planning.scenario import load_scenario

    scenario = _with_vehicle(load_scenario(args.scenario), args)
    if args.depart_window is not None and args.objective == "length":
        raise BadInputError("--depart-window: only with --objective time or energy")
    budget = _budget(args)
    with _progress(_budget_evals(budget, args.pop), f"{args.algorithm} on {scenario.name}") as bar:
        result = plan(
            scenario,
            args.algorithm,
            budget=budget,
            pop_size=args.pop,
            seed=args.seed,
            encoding=args.encoding,
            sampling=args.sampling,
            params=parse_params(args.param, [args.algorithm]).get(args.algorithm),
            n_waypoints=args.waypoints,
            objective=args.objective,
            on_generation=bar.update,
            depart_window=args.depart_window,
        )
    diagnosis = None
    if not result.feasible:  # what stands in the way, and what might help
        from auvopt.planning.diagnose import diagnose

        diagnosis = diagnose(scenario, result.waypoints, objective=args.objective)
    out_dir = Path(args.out)
    json_path = Path(args.json) if args.json else out_dir / "plan.json"
    with AtomicOutput() as out:
        data = result.to_dict(plan_dir=json_path.parent)
        if diagnosis is not None:
            data["diagnosis"] = diagnosis.to_dict()
        out.write_json(json_path, data)
        if args.figures:
            label = f"{args.algorithm} (F = {result.fitness:.4f})"
            fig = paths_figure(
                scenario, {label: result.waypoints}, feasible={label: result.feasible}
            )
            out.save_figure(out_dir / "plan_path.png", fig)
            fig = convergence_figure(
                scenario.name, {args.algorithm: [(result.history_evals, result.history)]}
            )
            out.save_figure(out_dir / "plan_convergence.png", fig)
    rep = result.report
    print(
        f"{scenario.name}: {args.algorithm}, seed {args.seed}, "
        f"{int(result.history_evals[-1])} evaluations in {result.time_s:.2f} s"
    )
    print(
        f"  fitness {rep.F:.5f}   length {rep.length:.1f} m (F1 {rep.F1:.4f})   "
        f"smoothness F2 {rep.F2:.4f}   feasible {'yes' if rep.feasible else 'NO'}"
        + (
            ""
            if rep.feasible
            else f" (V_O {rep.V_O:.3g}, V_psi {rep.V_psi:.3g}, V_theta {rep.V_theta:.3g}"
            f", V_depth {rep.V_depth:.3g}, V_altitude {rep.V_altitude:.3g})"
        )
    )
    if result.stages is not None:
        print("  " + _stages_line(result.stages))
    if rep.time is not None:
        water = "the scenario's current" if scenario.current is not None else "still water"
        from auvopt.vehicle.library import cruise_speed

        speed = cruise_speed(scenario.vehicle)
        print(f"  travel time {rep.time:.1f} s at {speed:g} m/s through the water ({water})")
    if result.flow is not None:
        tr = result.flow.trajectory
        print(
            f"  {args.objective}-optimal trajectory (Zermelo polish from the {result.flow.seed} "
            f"seed): departs at {tr.departure:.1f} s, travel time {tr.duration:.1f} s, "
            f"energy {tr.energy / 1e3:.1f} kJ, verified (arrival error {tr.arrival_error:.2g} m)"
        )
    print("  wrote " + ", ".join(str(p) for p in out.destinations))
    if diagnosis is not None:
        print(
            f"auvopt plan: no feasible path found on {scenario.name} with {args.algorithm}: "
            + diagnosis.line(),
            file=sys.stderr,
        )
    return EXIT_OK if result.feasible else EXIT_INVALID


# --- track -------------------------------------------------------------------------------------
def _read_plan(args):
    """``(plan JSON, scenario, waypoints)`` of ``args.plan``, the scenario flown by
    ``--vehicle``/``--speed``; its implausible values are warned about for the speed it is
    flown at (the vehicle's)."""
    from auvopt.planning.datafiles import plan_document
    from auvopt.planning.plausibility import warn_implausible
    from auvopt.sim.vehicle_settings import settings_for_vehicle

    p = Path(args.plan)
    data = read_json_object(p, "written by 'auvopt plan'", BadInputError)
    scenario, W = plan_document(data, p, BadInputError)  # with the plan's data files
    scenario = _with_vehicle(scenario, args)
    warn_implausible(scenario, settings_for_vehicle(scenario.vehicle).u_d)  # the speed it flies
    return data, scenario, W


def _planned_trajectory(data: dict, path: str):
    """``(trajectory or None, departure)`` of a plan JSON (``"trajectory"``: time/energy plans)."""
    import math

    import numpy as np

    traj = data.get("trajectory")
    if traj is None:
        return None, 0.0
    try:
        P = np.asarray(traj["p"], dtype=float)
        dep, T = float(traj["departure"]), float(traj["time"])
    except (KeyError, TypeError, ValueError):
        raise BadInputError(f"{path}: trajectory: expected p, departure and time") from None
    if P.ndim != 2 or P.shape[1] != 3 or len(P) < 2 or not np.isfinite(P).all():
        raise BadInputError(f"{path}: trajectory.p: expected a list of >= 2 finite [x, y, z]")
    if not (np.isfinite(dep) and dep >= 0 and np.isfinite(T) and T > 0):
        raise BadInputError(f"{path}: trajectory: departure {dep}, time {T}: need >= 0 and > 0")
    try:
        u = np.asarray(traj.get("speed", ()), dtype=float).reshape(-1)
        E = float(traj.get("energy", math.nan))
    except (TypeError, ValueError):
        raise BadInputError(f"{path}: trajectory: speed, energy: expected numbers") from None
    if u.shape != (len(P) - 1,) or not np.all(np.isfinite(u)) or not np.all(u > 0):
        raise BadInputError(
            f"{path}: trajectory.speed: expected {len(P) - 1} finite speeds > 0 (m/s), one per "
            f"interval of p; got {u.size}"
        )
    out = {"p": P, "time": T, "speed": u, "energy": E, "reference": None}
    if all(k in traj for k in ("t", "psi", "theta")):  # dense: flown in time (guidance trajectory)
        from auvopt.planning.zermelo import water_velocity

        try:
            t = np.asarray(traj["t"], dtype=float).reshape(-1)
            w = water_velocity(traj["psi"], traj["theta"], u)
        except (TypeError, ValueError):
            raise BadInputError(f"{path}: trajectory: t, psi, theta: expected numbers") from None
        if t.shape != (len(P),) or w.shape != (len(P) - 1, 3) or not np.isfinite(w).all():
            raise BadInputError(
                f"{path}: trajectory: expected {len(P)} times t and {len(P) - 1} finite psi, theta"
            )
        out["reference"] = (t, w)
    return out, dep


def cmd_track(args) -> int:
    from auvopt.experiments.figures import tracking_figures
    from auvopt.experiments.output import AtomicOutput
    from auvopt.experiments.trajectory import track_json, write_full_npz
    from auvopt.sim import simulate
    from auvopt.vehicle.library import energy_params

    data, scenario, W = _read_plan(args)
    planned, start_time = _planned_trajectory(data, args.plan)
    if planned is not None:  # a time-/energy-optimal plan: fly its trajectory from its departure
        W = planned["p"]
    reference = None if planned is None else planned["reference"]
    # a trajectory with its times is flown in time; one without, along its nodes with ILOS; a
    # path in a current with ILOS too (the lookahead law keeps a standing offset in a current)
    if planned is None:
        default = "lookahead" if scenario.current is None else "ilos"
    else:
        default = "ilos" if reference is None else "trajectory"
    guidance = args.guidance or default
    if guidance == "trajectory" and reference is None:
        raise BadInputError(f"{args.plan}: --guidance trajectory needs a plan with a trajectory")
    report = simulate(
        W,
        scenario,
        guidance=guidance,
        start_time=start_time,
        speed_schedule=None if planned is None or guidance == "trajectory" else planned["speed"],
        reference=reference if guidance == "trajectory" else None,
    )
    energy = None if planned is None else report.energy(energy_params(scenario.vehicle))
    out_dir = Path(args.out) if args.out else Path(args.plan).parent
    json_path = Path(args.json) if args.json else out_dir / "track.json"
    with AtomicOutput() as out:
        full = None
        if args.full:
            full = write_full_npz(out, json_path.with_suffix(".npz"), report)
        data_out = track_json(report, args.every, None if full is None else full.name)
        if planned is not None:
            data_out["planned"] = {
                "departure": start_time,
                "time": planned["time"],
                "flown_over_planned": (
                    None if report.time_to_goal is None else report.time_to_goal / planned["time"]
                ),
                "energy": planned["energy"],
                "flown_energy": energy,
                "flown_energy_over_planned": energy / planned["energy"],
            }
        out.write_json(json_path, {"plan": str(args.plan), **data_out})
        for name, fig in (tracking_figures(report, scenario) if args.figures else {}).items():
            out.save_figure(out_dir / f"track_{name}.png", fig)
    ttg = "not reached" if report.time_to_goal is None else f"{report.time_to_goal:.1f} s"
    flown = "" if scenario.vehicle is None else f" by {scenario.vehicle.model}"
    print(f"{scenario.name}: tracked {data.get('algorithm', '?')} plan{flown} — {report.status}")
    if planned is not None:
        t_goal = report.time_to_goal
        flown = (
            "not reached"
            if t_goal is None
            else f"{t_goal:.1f} s ({t_goal / planned['time']:.4f} x planned)"
        )
        print(
            f"  flew the planned trajectory from its departure at {start_time:.1f} s "
            f"({guidance}): planned {planned['time']:.1f} s, flown {flown}; energy planned "
            f"{planned['energy'] / 1e3:.2f} kJ, flown {energy / 1e3:.2f} kJ "
            f"({energy / planned['energy']:.4f} x planned)"
        )
    print(
        f"  time to goal {ttg}   cross-track RMS {report.cross_track_rms:.3f} m "
        f"(max {report.cross_track_max:.3f})   vertical RMS {report.vertical_rms:.3f} m "
        f"(max {report.vertical_max:.3f})"
    )
    print(
        f"  flown clearance (raw obstacles) {report.min_clearance:.2f} m   control effort "
        f"{report.control_effort:.1f} s   inside space {'yes' if report.inside_space else 'NO'}"
        f"   verified {'yes' if report.verified else 'NO'}"
    )
    print(
        "  margins kept (clearance / margin, time inside): "
        + ", ".join(
            f"{k} {m['clearance']:.2f} / {m['margin']:g} m, {m['intrusion_time']:.1f} s"
            for k, m in report.margins.items()
            if m["clearance"] is not None
        )
    )
    print("  wrote " + ", ".join(str(p) for p in out.destinations))
    return EXIT_OK if report.verified else EXIT_INVALID


# --- robust ------------------------------------------------------------------------------------
def cmd_robust(args) -> int:
    from auvopt import cli_robust

    data, scenario, W = _read_plan(args)
    return cli_robust.run(args, data, scenario, W)


def _with_vehicle(scenario, args):
    """The scenario flown by ``--vehicle``/``--speed`` (unchanged without them)."""
    from auvopt.planning.vehicle_table import with_vehicle

    return with_vehicle(scenario, args.vehicle, args.speed)


def _add_vehicle(p) -> None:
    from auvopt.vehicle.library import VEHICLE_MODELS

    p.add_argument(
        "--vehicle",
        metavar="MODEL",
        help=f"the vehicle ({', '.join(VEHICLE_MODELS)}; default the scenario's [vehicle], "
        "else paper)",
    )
    p.add_argument(
        "--speed",
        type=_positive_float,
        help="cruise speed through the water, m/s (default the vehicle's)",
    )


# --- vehicle, export ---------------------------------------------------------------------------
def cmd_vehicle_show(args) -> int:
    from auvopt.sim.vehicle_settings import vehicle_limits
    from auvopt.vehicle.library import vehicle_spec

    info = vehicle_limits(vehicle_spec(args.name, args.speed))
    if args.json:
        from auvopt.experiments.output import json_safe

        print(json.dumps(json_safe(info), indent=2))
        return EXIT_OK
    print(f"{info['model']} at {info['speed']:g} m/s — {info['source']}")
    print("  parameters: " + ", ".join(f"{k} {v:.4g}" for k, v in info["params"].items()))
    print(
        f"  actuators: tau_u_max {info['tau_u_max']:.4g} N, tau_q_max {info['tau_q_max']:.4g} "
        f"N·m, tau_r_max {info['tau_r_max']:.4g} N·m"
    )
    e = info["energy"]
    print(
        f"  power P(u) = k u³ + P_hotel: propulsion_k {e['propulsion_k']:.4g} W s³/m³, "
        f"hotel_power {e['hotel_power']:.4g} W, speed {e['speed_min']:g}-{e['speed_max']:g} m/s"
    )
    slow = "" if info["steady_turn_thrust_ok"] else ", thrust-limited"
    print(
        f"  steady turn at full yaw moment: radius {info['steady_turn_radius_m']:.2f} m at "
        f"{info['steady_turn_yaw_rate_deg_s']:.2f} deg/s, surge "
        f"{info['steady_turn_surge_m_s']:.2f} m/s{slow} (flown in closed loop: "
        f"{info['simulated_turn_radius_m']:.2f} m)"
    )
    print(f"  steepest steady pitch {info['steepest_steady_pitch_deg']:.1f} deg")
    print(
        f"  heading step {info['heading_step_deg']:g} deg (closed loop): time constant "
        f"{info['heading_time_constant_s']:.2f} s, settled (2 %) at "
        f"{info['heading_settling_time_s']:.1f} s"
    )
    print(
        f"  planner limits when a scenario sets none: max_turn_deg "
        f"{info['planner_max_turn_deg']:.2f}, max_pitch_deg {info['planner_max_pitch_deg']:.2f}"
    )
    return EXIT_OK


def _origin(text: str | None):
    if text is None:
        return None
    parts = text.split(",")
    try:
        lat, lon = (float(v) for v in parts)
    except ValueError:
        raise BadInputError(f"--origin = {text!r}: expected LAT,LON in degrees") from None
    return (lat, lon)


def cmd_export(args) -> int:
    from auvopt.experiments.output import AtomicOutput
    from auvopt.mission import export, load_mission_path

    mission = load_mission_path(args.plan, _origin(args.origin))
    if mission.verified is False and not args.force:
        raise BadInputError(
            f"{args.plan}: the tracked flight was not verified; export it anyway with --force"
        )
    text = export(mission, args.format)
    with AtomicOutput() as out:
        out.write_text(args.out, text)
    if mission.verified is None:
        print(f"note: {args.plan} was never tracked (auvopt track verifies it)", file=sys.stderr)
    print(f"{mission.name}: {len(mission.waypoints)} waypoints as {args.format} -> {args.out}")
    return EXIT_OK


# --- compare -----------------------------------------------------------------------------------
def cmd_compare(args) -> int:
    from auvopt.experiments.compare_report import write_comparison
    from auvopt.experiments.runner import compare
    from auvopt.planning.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    names = [a.strip() for a in args.algorithms.split(",") if a.strip()]
    if not names:
        raise BadInputError("--algorithms: give at least one algorithm name")
    budget = _budget(args)
    total = len(names) * args.runs * _budget_evals(budget, args.pop)
    with _progress(total, f"compare on {scenario.name}") as bar:
        result = compare(
            scenario,
            names,
            runs=args.runs,
            budget=budget,
            pop_size=args.pop,
            seed=args.seed,
            params=parse_params(args.param, names),
            n_waypoints=args.waypoints,
            on_generation=bar.update,
        )
    paths, markdown = write_comparison(result, Path(args.out))
    print(markdown)
    print("wrote " + ", ".join(str(p) for p in paths))
    return EXIT_OK if result.best().feasible else EXIT_INVALID


# --- bench -------------------------------------------------------------------------------------
def cmd_bench(args) -> int:
    from auvopt.benchmarks.headlines import write_headlines
    from auvopt.benchmarks.suite import run_suite, write_report

    if args.headlines and not Path(args.headlines).is_file():
        raise BadInputError(f"--headlines {args.headlines}: no such file")
    if (args.sections is None) != (args.update is None):
        raise BadInputError("--sections and --update: give both (or neither)")
    if args.from_results:
        if args.quick or args.sections:
            raise BadInputError("--quick / --sections: not with --from-results (nothing is run)")
        report, results = write_report(args.from_results, args.out)
        print(f"wrote {report} from {args.from_results}")
    elif args.sections:
        from auvopt.benchmarks.headlines import load_results
        from auvopt.benchmarks.suite import SECTION_KEYS, report_markdown

        names = tuple(k.strip() for k in args.sections.split(",") if k.strip())
        unknown = [k for k in names if k not in SECTION_KEYS]
        if unknown or not names:
            raise BadInputError(
                f"--sections {args.sections}: unknown section (known: {', '.join(SECTION_KEYS)})"
            )
        base = load_results(args.update, render=report_markdown)
        if bool(base.get("quick")) != bool(args.quick):
            raise BadInputError(f"--update {args.update}: saved with quick = {base.get('quick')}")
        out_dir = Path(args.out) if args.out else Path(args.update).parent
        log = lambda m: print(m, file=sys.stderr)  # noqa: E731
        results = run_suite(args.quick, out_dir, log=log, sections=names, base=base)
        print(f"re-measured {', '.join(names)}; wrote {out_dir / 'report.md'}")
    else:
        out_dir = Path(args.out or "out/bench")
        results = run_suite(args.quick, out_dir, log=lambda m: print(m, file=sys.stderr))
        print((out_dir / "report.md").read_text(encoding="utf-8"))
        print(f"wrote {out_dir / 'report.md'} ({results['elapsed_s']:.0f} s)")
    if args.headlines:
        write_headlines(args.headlines, results)
        print(f"wrote the headlines into {args.headlines}")
    return EXIT_OK


# --- study -------------------------------------------------------------------------------------
def cmd_study(args) -> int:
    from auvopt.experiments.runner import Budget
    from auvopt.experiments.study import (
        StudyFailedError,
        grid_settings,
        parse_grid,
        study,
        summary_table,
    )

    if not args.out.endswith(".csv"):
        raise BadInputError(f"--out {args.out}: expected a .csv file")
    settings = grid_settings(args.algorithm, parse_grid(args.grid))
    try:
        result = study(
            args.scenario,
            settings,
            args.out,
            runs=args.runs,
            budget=Budget(n_evals=args.evals),
            pop_size=args.pop,
            scheduler=args.scheduler,
            n_workers=args.workers,
        )
    except StudyFailedError as exc:
        print(f"auvopt: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return EXIT_ERROR
    print(summary_table(result))
    best = result.best()
    print(
        f"best setting: {' '.join(f'{k}={best[k]}' for k in result.param_columns)} on "
        f"{best['scenario']} (mean F {best['mean_fitness']:.5g}, feasible "
        f"{best['feasible_rate']:.0%})"
    )
    print(
        f"wrote {result.path} ({len(result.rows)} rows; {result.n_submitted} runs done now, "
        f"{result.n_skipped} already there)"
    )
    return EXIT_OK if any(r["feasible"] for r in result.rows) else EXIT_INVALID


# --- view --------------------------------------------------------------------------------------
def cmd_view(args) -> int:
    from auvopt.experiments.output import AtomicOutput
    from auvopt.viz import figure, read_view_inputs, to_html

    if not args.out.endswith((".html", ".htm")):
        raise BadInputError(f"--out {args.out}: expected an .html file")
    v = read_view_inputs(args.files)
    fig = figure(v.scenario, v.plans, track=v.track, robust=v.robust)
    with AtomicOutput() as out:
        out.write_text(args.out, to_html(fig))
    size = Path(args.out).stat().st_size / 1e6
    print(f"{v.scenario.name}: {len(v.plans)} path(s){', a flight' if v.track else ''}")
    print(f"  wrote {args.out} ({size:.1f} MB, opens offline)")
    return EXIT_OK


# --- scenario generate / show -----------------------------------------------------------------
def cmd_scenario_generate(args) -> int:
    from auvopt.experiments.certify import CertificationError, CertifySettings, generate_certified
    from auvopt.experiments.output import AtomicOutput
    from auvopt.planning.generate import SceneOptions

    if not args.out.endswith(".toml"):
        raise BadInputError(f"--out {args.out}: expected a .toml file")
    options = SceneOptions(
        kind=args.kind,
        size=tuple(args.size),
        difficulty=args.difficulty,
        walls=args.walls,
        obstacles=args.obstacles,
        waypoints=args.waypoints,
        safety_margin=args.margin,
        max_turn_deg=args.max_turn,
        max_pitch_deg=args.max_pitch,
    )
    settings = CertifySettings(
        time_limit=args.certify_time,
        seeds=tuple(range(1, args.certify_runs + 1)),
        max_tries=args.max_tries,
        use_witness=not args.no_witness,
    )
    try:
        c = generate_certified(options, args.seed, settings)
    except CertificationError as exc:
        print(f"auvopt: {exc}; nothing written", file=sys.stderr)
        return EXIT_INVALID
    sc, cert = c.scenario, c.certificate
    with AtomicOutput() as out:
        out.write_text(args.out, sc.to_toml())
    print(
        f"{sc.name}: {len(sc.spheres)} spheres, {len(sc.boxes)} boxes, {sc.n_waypoints} waypoints; "
        f"certified solvable by {cert.method} (F = {cert.report.F:.4f}, length "
        f"{cert.report.length:.1f} m) after {c.tries} attempt(s) in {cert.time_s:.1f} s"
    )
    print(f"  wrote {args.out}")
    return EXIT_OK


def cmd_scenario_show(args) -> int:
    import numpy as np

    from auvopt.experiments.output import AtomicOutput
    from auvopt.experiments.plan_figures import paths_figure
    from auvopt.planning.problem import AUVPathProblem
    from auvopt.planning.scenario import load_scenario

    sc = load_scenario(args.file)
    out_png = Path(args.out) if args.out else Path(Path(args.file).stem + ".png")
    if out_png.suffix != ".png":
        raise BadInputError(f"--out {out_png}: expected a .png file")
    problem = AUVPathProblem(sc)
    line = np.linspace(sc.start_array, sc.goal_array, sc.n_waypoints + 2)
    blocked = not problem.report(problem.encode(line)).feasible
    title = (
        f"Scene {sc.name}: {len(sc.spheres)} spheres, {len(sc.boxes)} boxes, margin "
        f"{sc.safety_margin:g} m (light), n = {sc.n_waypoints}; straight line "
        + ("blocked" if blocked else "free")
    )
    fig = paths_figure(sc, {"straight line start-goal": line[[0, -1]]}, title=title)
    with AtomicOutput() as out:
        out.save_figure(out_png, fig)
    print(
        f"{sc.name}: space {list(sc.lower)} - {list(sc.upper)} m, {sc.n_obstacles} obstacles, "
        f"straight line {problem.L_SE:.1f} m ({'blocked' if blocked else 'free'})"
    )
    print(f"  wrote {out_png}")
    return EXIT_OK


# --- parser ------------------------------------------------------------------------------------
def _add_budget(p, default_evals=10_000):
    g = p.add_mutually_exclusive_group()
    g.add_argument("--gens", type=_positive_int, help="budget in generations")
    g.add_argument(
        "--evals",
        type=_positive_int,
        default=default_evals,
        help="budget in evaluations (default %(default)s)",
    )
    p.add_argument(
        "--pop",
        type=_positive_int,
        default=DEFAULT_POP_SIZE,
        help="swarm/population size (%(default)s)",
    )


def _add_param_waypoints(p, prefixed: bool):
    p.add_argument(
        "--param",
        action="append",
        metavar="[ALGORITHM:]KEY=VALUE" if prefixed else "KEY=VALUE",
        help="algorithm parameter, checked like a constructor keyword (repeatable)"
        + ("; without ALGORITHM: for every algorithm compared" if prefixed else ""),
    )
    p.add_argument(
        "--waypoints",
        type=_positive_int,
        help="number of free waypoints n (default: the scenario's mission.waypoints)",
    )


def build_parser() -> argparse.ArgumentParser:
    from auvopt import __version__
    from auvopt.experiments.names import ALGORITHM_NAMES, COMPARE_ALGORITHMS, DEFAULT_ALGORITHM

    ap = _Parser(prog="auvopt", description="3D AUV path planning (pymoo) + CasADi tracking")
    ap.add_argument("--version", action="version", version=f"auvopt {__version__}")
    ap.add_argument(
        "--debug",
        action="store_true",
        help="on an error, print the traceback after its one line (allowed anywhere)",
    )
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("plan", help="plan a path on a scenario")
    p.add_argument("scenario", help="scenario file or shipped name (space1, space2, ...)")
    p.add_argument(
        "--algorithm",
        default=DEFAULT_ALGORITHM,
        choices=list(ALGORITHM_NAMES),
        help="planner (default %(default)s)",
    )
    _add_budget(p, default_evals=PLAN_EVALS)
    _add_param_waypoints(p, prefixed=False)
    p.add_argument("--seed", type=_seed, default=1, help="random seed (%(default)s)")
    p.add_argument(
        "--encoding",
        default="absolute",
        choices=["absolute", "corridor", "corridor-roadmap"],
        help="decision vector: absolute waypoints (the paper's, default), offsets in a corridor "
        "along the straight line, or along the shortest roadmap route",
    )
    p.add_argument(
        "--sampling",
        default="uniform",
        choices=["uniform", "roadmap"],
        help="initial population: uniform (default) or a quarter on OMPL roadmap routes "
        "(planners that take sampling=; the hybrid always uses the roadmap)",
    )
    p.add_argument(
        "--objective",
        default="length",
        choices=["length", "time", "energy"],
        help="F1: path length (the paper's, default), travel time through the scenario's "
        "current at the vehicle's speed (1.5 m/s by default), or propulsion + hotel energy "
        "(time and energy: the swarm and a flow lattice seed a Zermelo trajectory polish that "
        "may drift with the current)",
    )
    p.add_argument(
        "--depart-window",
        type=_depart_window,
        metavar="T0,T1",
        help="choose the departure time (s since the field's mission start) in [T0, T1] "
        "(time and energy objectives, for a current that changes in time)",
    )
    p.add_argument("--out", default="out", help="folder for the figures (default ./%(default)s)")
    p.add_argument("--json", help="plan JSON file (default OUT/plan.json)")
    _add_no_figures(p)
    _add_vehicle(p)
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("track", help="verify a planned path by closed-loop tracking")
    p.add_argument("plan", help="plan JSON written by 'auvopt plan'")
    p.add_argument("--out", help="folder for the figures (default: the plan's folder)")
    p.add_argument("--json", help="tracking report JSON (default OUT/track.json)")
    p.add_argument(
        "--every",
        type=_positive_float,
        default=1.0,
        help="time step (s) of the JSON time series (default %(default)s; scalars are exact)",
    )
    p.add_argument(
        "--full",
        action="store_true",
        help="also write every series at full resolution to the JSON's .npz sidecar",
    )
    _add_no_figures(p)
    p.add_argument(
        "--guidance",
        choices=("lookahead", "ilos", "trajectory"),
        default=None,
        help="guidance law: the paper's lookahead (the default in still water), integral LOS "
        "(the default in a current, whose drift it integrates out), or trajectory (the default "
        "for a time/energy plan's trajectory: flown in time, the planned position at the planned "
        "time, in the current it was planned for)",
    )
    _add_vehicle(p)
    p.set_defaults(func=cmd_track)

    p = sub.add_parser("robust", help="Monte Carlo robustness of a planned path")
    p.add_argument("plan", help="plan JSON written by 'auvopt plan'")
    from auvopt.cli_robust import add_arguments

    add_arguments(p, _positive_int, _seed)
    _add_vehicle(p)
    p.set_defaults(func=cmd_robust)

    _add_mission_parsers(sub)

    p = sub.add_parser("compare", help="the paper's comparison of planners")
    p.add_argument("scenario")
    p.add_argument("--runs", type=_positive_int, default=8, help="runs per algorithm (%(default)s)")
    p.add_argument(
        "--algorithms",
        default=",".join(COMPARE_ALGORITHMS),
        help="comma-separated (default %(default)s)",
    )
    _add_budget(p)
    _add_param_waypoints(p, prefixed=True)
    p.add_argument("--seed", type=_seed, default=1, help="run r uses seed SEED + r (%(default)s)")
    p.add_argument("--out", default="out/compare", help="output folder (default %(default)s)")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("study", help="a parameter study on dask.distributed (one CSV row per run)")
    p.add_argument("scenario", nargs="+", help="scenario file(s) or shipped name(s)")
    p.add_argument("--algorithm", required=True, choices=list(ALGORITHM_NAMES), help="planner")
    p.add_argument(
        "--grid",
        action="append",
        required=True,
        metavar="PARAM=V1,V2,...",
        help="an algorithm keyword and its values (repeat for a grid)",
    )
    p.add_argument(
        "--runs", type=_positive_int, required=True, metavar="R", help="runs per setting"
    )
    p.add_argument(
        "--evals",
        type=_positive_int,
        default=10_000,
        metavar="E",
        help="budget in evaluations (default %(default)s)",
    )
    p.add_argument(
        "--pop",
        type=_positive_int,
        default=DEFAULT_POP_SIZE,
        help="swarm size unless gridded (%(default)s)",
    )
    p.add_argument(
        "--out", required=True, metavar="FILE.csv", help="the CSV (resumed if it exists)"
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="an existing dask scheduler, e.g. tcp://host:8786 (default: a local cluster; "
        "'sync': no dask, in this process)",
    )
    p.add_argument(
        "--workers",
        type=_positive_int,
        default=2,
        help="worker processes of the local cluster (%(default)s)",
    )
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("bench", help="the benchmark suite, ratios against peers")
    p.add_argument(
        "--quick", action="store_true", help="a smoke run: small budgets, few sections' cases"
    )
    p.add_argument(
        "--out",
        help="report folder (default out/bench; with --from-results, the results' folder)",
    )
    p.add_argument(
        "--headlines",
        metavar="FILE",
        help="write the headline block between <!-- headlines:start/end --> in FILE (README.md)",
    )
    p.add_argument(
        "--from-results",
        metavar="JSON",
        help="run nothing: rewrite report.md (and --headlines FILE) from a saved results.json",
    )
    p.add_argument(
        "--sections",
        metavar="A,B,...",
        help="re-measure only these sections (keys of results.json: "
        "evaluate, simulation, quality, growth, budget, generated, constrained, default_planner, "
        "viewer, flows) into the saved results.json given by --update; the others stay as saved",
    )
    p.add_argument(
        "--update", metavar="JSON", help="with --sections: the saved results.json to update"
    )
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("view", help="an interactive 3D view in one self-contained HTML file")
    p.add_argument(
        "files",
        nargs="+",
        metavar="FILE",
        help="JSON written by 'auvopt plan', 'track', 'compare' (runs.json) or 'robust'; "
        "at least one with the scenario (a plan or runs.json)",
    )
    p.add_argument("--out", default="view.html", help="the HTML file (default %(default)s)")
    p.set_defaults(func=cmd_view)
    p = sub.add_parser("scenario", help="generate certified scenes, or draw one")
    ssub = p.add_subparsers(dest="scenario_command", required=True, parser_class=_Parser)
    _add_scenario_parsers(ssub)
    return ap


def _add_mission_parsers(sub) -> None:
    from auvopt.mission import FORMATS
    from auvopt.vehicle.library import VEHICLE_MODELS

    p = sub.add_parser("vehicle", help="the vehicle library")
    vsub = p.add_subparsers(dest="vehicle_command", required=True, parser_class=_Parser)
    p = vsub.add_parser("show", help="a vehicle's parameters and the limits its model derives")
    p.add_argument("name", choices=list(VEHICLE_MODELS), help="vehicle model")
    p.add_argument("--speed", type=_positive_float, help="cruise speed, m/s (the vehicle's)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_vehicle_show)

    p = sub.add_parser("export", help="a plan (or tracked plan) as a mission file")
    p.add_argument("plan", metavar="PLAN_OR_TRACK", help="plan or track JSON")
    p.add_argument("--format", required=True, choices=list(FORMATS), help="mission format")
    p.add_argument("--out", required=True, metavar="FILE", help="the mission file")
    p.add_argument(
        "--origin", metavar="LAT,LON", help="geographic origin of a scene in local metres"
    )
    p.add_argument(
        "--force", action="store_true", help="export a tracked flight that was not verified"
    )
    p.set_defaults(func=cmd_export)


def _add_scenario_parsers(ssub) -> None:
    from auvopt.planning.generate import KINDS

    p = ssub.add_parser("generate", help="a generated scene, certified solvable, as TOML")
    p.add_argument("kind", choices=list(KINDS), help=", ".join(KINDS))
    p.add_argument("--seed", type=_seed, default=1, help="random seed (%(default)s)")
    p.add_argument("--out", required=True, metavar="FILE.toml", help="the scenario file")
    p.add_argument(
        "--size",
        type=float,
        nargs=3,
        default=(500.0, 500.0, 100.0),
        metavar=("L", "W", "D"),
        help="space [0,L]x[0,W]x[0,D] in m (%(default)s)",
    )
    p.add_argument("--difficulty", type=float, default=0.5, help="in [0, 1] (%(default)s)")
    p.add_argument("--walls", type=int, help="number of walls (walls, maze, mix)")
    p.add_argument("--obstacles", type=int, help="number of forest obstacles (forest, mix)")
    p.add_argument("--waypoints", type=int, help="free waypoints n (default by kind; climb: 5-6)")
    p.add_argument("--margin", type=float, default=5.0, help="safety margin in m (%(default)s)")
    p.add_argument("--max-turn", type=float, default=60.0, help="max turn in degrees (%(default)s)")
    p.add_argument(
        "--max-pitch", type=float, help="max pitch in degrees (30; climb: drawn in 20-30)"
    )
    p.add_argument(
        "--certify-time",
        type=_positive_float,
        default=2.0,
        help="wall time (s) of each certifying OMPL call (%(default)s)",
    )
    p.add_argument(
        "--certify-runs",
        type=_positive_int,
        default=3,
        help="certifying OMPL + SLSQP tries, seeds 1..R (%(default)s)",
    )
    p.add_argument(
        "--max-tries",
        type=_positive_int,
        default=5,
        help="attempts (sub-seeds) before giving up (%(default)s)",
    )
    p.add_argument(
        "--no-witness",
        action="store_true",
        help="certify by OMPL + SLSQP only, not by the generator's witness route",
    )
    p.set_defaults(func=cmd_scenario_generate)

    p = ssub.add_parser("show", help="a figure of a scenario (3D, top and side views)")
    p.add_argument("file", help="scenario file or shipped name")
    p.add_argument("--out", metavar="PNG", help="the figure (default ./<file stem>.png)")
    p.set_defaults(func=cmd_scenario_show)


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def main(argv=None) -> int:
    """Entry point of the ``auvopt`` console script; returns the exit status (module docstring).

    ``--debug`` anywhere on the line prints the traceback of an error after its one line."""
    import traceback
    import warnings

    from auvopt.errors import InputError

    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    try:
        with warnings.catch_warnings():
            warnings.showwarning = _show_plausibility(warnings.showwarning)
            args = build_parser().parse_args(argv)
            return args.func(args)
    except SystemExit as exc:  # --help / --version
        return int(exc.code or 0)
    except KeyboardInterrupt:
        print("auvopt: interrupted; no output was written", file=sys.stderr)
        return EXIT_ERROR
    except InputError as exc:  # BadInputError, ScenarioError, SettingsError, UnknownAlgorithm, ...
        error, status, line = exc, EXIT_BAD_INPUT, f"auvopt: error: {_one_line(exc)}"
    except ImportError as exc:  # a package the command needs is not installed (ompl, dask, ...)
        name = (exc.name or "").split(".")[0]
        error, status = exc, EXIT_ERROR
        line = (
            f"auvopt: error: this command needs the package {name!r}, which cannot be imported "
            f"({_one_line(exc)}); install it: python -m pip install {name}"
            if name
            else f"auvopt: error: a package the command needs cannot be imported ({_one_line(exc)})"
        )
    except OSError as exc:
        error, status, line = exc, EXIT_ERROR, f"auvopt: error: {_one_line(exc)}"
    except Exception as exc:  # a defect of auvopt, not of the input
        error, status = exc, EXIT_ERROR
        line = f"auvopt: internal error: {type(exc).__name__}: {_one_line(exc)}" + (
            "" if debug else " (run again with --debug for the traceback)"
        )
    if debug:
        traceback.print_exception(error, file=sys.stderr)
    print(line, file=sys.stderr)
    return status


def _show_plausibility(show):
    """``warnings.showwarning`` printing a :class:`~auvopt.errors.PlausibilityWarning` as one
    line ``auvopt: warning: ...`` (other warnings as ``show`` does)."""
    from auvopt.errors import PlausibilityWarning

    def shown(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, PlausibilityWarning):
            print(f"auvopt: warning: {_one_line(message)}", file=sys.stderr)
        else:
            show(message, category, filename, lineno, file, line)

    return shown


def run() -> None:
    sys.exit(main())
