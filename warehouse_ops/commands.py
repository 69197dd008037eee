"""What the CLI commands do, as importable functions."""
from __future__ import annotations

import io
import sys
import warnings
from pathlib import Path

from .catalogue import ROUTING, SLOTTING, check_policy_names
from .errors import InputError, shown
from .extras import learn_extra
from .inputfiles import check_size
from .kpi_catalogue import shown_in
from .outputs import default_out, staged, write_text, writing
from .rundir import write_run


def resolve_scenario(args):
    """The scenario of a command: file, --set overrides, then the dedicated flags."""
    from .overrides import flagged
    from .scenario import load_scenario
    sets = list(args.set)
    if getattr(args, "routing", None):
        sets.append(flagged("--routing", "policies.routing", args.routing))
    if getattr(args, "slotting", None):
        sets.append(flagged("--slotting", "policies.slotting", args.slotting))
    if getattr(args, "seed", None) is not None:
        sets.append(flagged("--seed", "seed", args.seed))
    if getattr(args, "duration", None) is not None:
        sets.append(flagged("--duration", "duration_s", args.duration))
    return load_scenario(args.scenario, sets)


def policy_dirs(dirs: list[str]) -> dict[str, str]:
    """Each --policy folder by the decision it answers (read from its policy.json)."""
    from .policy_cache import read_policy_dir
    return {read_policy_dir(d)["decision"]: d for d in dirs}


def run_command(args) -> int:
    """``run``: simulate, then write every output of CONTRACT into --out."""
    scenario = resolve_scenario(args)
    dirs = policy_dirs(args.policy)
    out = Path(args.out) if args.out else default_out("run", scenario.name)
    from .simulation import build_layout
    layout = build_layout(scenario)
    with staged(out) as tmp:
        result = write_run(scenario, layout, tmp, dirs, report=not args.no_report)
    k = result.kpis
    print(f"{scenario.name}: {k['orders_completed']} of {k['orders_arrived']} orders done, "
          f"{k['throughput_per_hour']:.1f}/h, cycle time {k['cycle_time_mean_s']:.0f} s mean, "
          f"{k['travel_cells']} robot moves in {result.wall_time_s:.1f} s wall")
    print(out / ("report.html" if not args.no_report else "kpis.json"))
    return 0


def compare_command(args) -> int:
    """``compare``: the policy grid over N replications with common random numbers; CSVs and the report."""
    from .compare import (
        check_replications,
        learned_dirs,
        parse_names,
        run_comparison,
        scenario_variants,
        write_comparison,
    )
    from .overrides import flagged
    from .policy_cache import DEFAULT_CACHE, dirs_by_policy
    from .scenario import load_scenario
    from .simulation import build_layout
    sets = list(args.set) + ([flagged("--seed", "seed", args.seed)] if args.seed is not None else [])
    check_replications(args.replications)
    scenario = load_scenario(args.scenario, sets)
    routing = parse_names(args.routing, "--routing", ROUTING)
    slotting = parse_names(args.slotting or scenario.policies.slotting, "--slotting", SLOTTING)
    layout = build_layout(scenario)
    variants = scenario_variants(args.scenario, sets, args.vary, layout)
    say = lambda text: print(text, file=sys.stderr)  # noqa: E731
    given = dirs_by_policy(args.policy)
    out = Path(args.out) if args.out else default_out("compare", scenario.name)
    with staged(out) as tmp:  # first: an unwritable --out fails before the work, not after
        dirs = learned_dirs(routing + slotting, given, scenario, layout, DEFAULT_CACHE, say)
        curves = training_curves(dirs)  # before the runs: a broken curves.csv fails at once
        result = run_comparison(scenario, layout, routing, slotting, args.replications, dirs, args.executor,
                                variants=variants)
        write_comparison(result, scenario, layout, tmp, curves)
    print(comparison_lines(result))
    print(out / "report.html")
    return 0


def training_curves(dirs: dict[str, str]):
    """Each learned policy's ``curves.csv`` (when its folder has one), by policy name; a broken one is an input error."""
    import pandas as pd
    curves = {}
    for name, folder in dirs.items():
        path = Path(folder) / "curves.csv"
        if path.is_file():
            check_size(path)
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("error", pd.errors.ParserWarning)  # rows longer than the header
                    df = pd.read_csv(path, index_col=False)
                y = "win_rate" if "win_rate" in df else "reward"
                df[["episode", y]].astype(float)
            except (KeyError, ValueError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.ParserWarning) as err:
                raise InputError(f"{path}: not a training curves CSV (numeric episode and reward or win_rate "
                                 f"columns): {shown(str(err))}") from None
            curves[name] = df
    return curves


def comparison_lines(result) -> str:
    """The terminal summary: timing, the report's bottom line, then per KPI of the ``terminal`` view the baseline's
    mean and the separated differences."""
    from .report.bottom_line import bottom_line  # the report package (plotly) loads only when a compare ends
    m = result.meta
    s = result.summary
    lines = [f"{m['scenario']}: {len(result.combos)} policies x {m['replications']} replications "
             f"in {result.wall_time_s:.1f} s ({m['executor']}); baseline {m['baseline']}",
             f"bottom line: {bottom_line(s).text}"]
    for kpi in shown_in("terminal"):
        rows = s[s["kpi"] == kpi]
        base = rows[rows["verdict"] == "baseline"]
        if base.empty or base["mean"].isna().all():
            continue
        others = rows[rows["verdict"] != "baseline"]
        cells = [f"{r.policy} {r.diff:+.3g} [{r.diff_low:+.3g}, {r.diff_high:+.3g}] {r.verdict}"
                 for r in others.itertuples() if r.verdict not in ("no difference", "too few replications")]
        rest = len(others) - len(cells)
        tail = (f"{'; ' if cells else ''}{rest} no separable difference" if rest else "")
        lines.append(f"  {kpi} (baseline {base['mean'].iloc[0]:.4g}): " + "; ".join(cells) + tail)
    return "\n".join(lines)


def train_command(args) -> int:
    """``train``: train a learned policy on a scenario and write its checkpoint, curves and report."""
    if args.kind == "slotting" and args.init:
        raise InputError("train slotting: --init is for 'train nav' (a Q-table trains from its start in seconds)")
    scenario = resolve_scenario(args)
    out = Path(args.out) if args.out else default_out(f"train-{args.kind}", scenario.name)
    from .simulation import build_layout
    layout = build_layout(scenario)
    if args.kind == "multi":
        return train_multi_command(args, scenario, layout, out)
    if args.kind == "slotting":
        with learn_extra("train slotting"):
            from learning.train_slotting import summary, train_slotting
        with staged(out) as tmp:
            result = train_slotting(scenario, layout, tmp, args.episodes, args.arg, progress=True)
    else:
        with learn_extra("train nav"):
            from learning.train_nav import (  # torch is imported only here
                summary,
                train_nav,
            )
        with staged(out) as tmp:
            result = train_nav(scenario, layout, tmp, args.episodes, args.arg, progress=True,
                               init=args.init)
    print(summary(scenario.name, result))
    print(out / "report.html")
    return 0


def train_multi_command(args, scenario, layout, out: Path) -> int:
    """``train multi``: per-robot Q-tables (learning/train_multi.py)."""
    if args.init is not None:
        raise InputError("train multi: --init is not supported (it starts from empty tables, as the paper does)")
    with learn_extra("train multi"):
        from learning.train_multi import summary, train_multi
    with staged(out) as tmp:
        result = train_multi(scenario, layout, tmp, args.episodes, args.arg, progress=True)
    print(summary(scenario.name, result))
    print(out / "report.html")
    return 0


def sweep_command(args) -> int:
    """``sweep``: run every point of a sweep file (resuming a partial sweep), results.parquet, the report."""
    from .sweep import load_sweep
    from .sweep_run import run_sweep
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers {args.workers}: must be at least 1")
    sweep = load_sweep(args.sweep, args.set)
    out = Path(args.out) if args.out else sweep.default_out
    with writing(out):
        done = run_sweep(sweep, out, args.executor, args.workers)
    print(f"{sweep.name}: {done.points} points ({done.resumed} already done, {done.ran} run on {args.executor}) "
          f"in {done.wall_s:.1f} s; results in {done.results}")
    print(done.report)
    print(sweep_lines(done.results))
    return 0


def sweep_lines(results: Path) -> str:
    """The sweep report's bottom line for the terminal, a sentence per line."""
    from .report.bottom_line import plain  # the report package (plotly) loads only when a sweep ends
    from .report.sweep_bottom_line import sweep_bottom_line
    from .report.sweep_data import read_results, sweep_report_data
    sentences = sweep_bottom_line(sweep_report_data(*read_results(results)))
    return "\n".join(f"bottom line: {plain(s)}" if i == 0 else f"  {plain(s)}" for i, s in enumerate(sentences))


def route_command(args) -> int:
    """``route``: answer path queries and write the CSV (and JSONL) of CONTRACT."""
    from .distances import DistanceMaps
    from .layout import read_grid
    from .queries import answer, read_pairs, read_scen, write_paths, write_results
    from .routing import make_router
    check_policy_names(args.routing)
    layout = read_grid(args.map)
    queries = read_scen(args.scen, layout) if args.scen else read_pairs(args.pairs, layout)
    router = make_router(args.routing, layout, DistanceMaps(layout.free), args.policy)
    answers = answer(router, layout, queries)
    buf = io.StringIO()
    write_results(answers, buf)
    if args.out:
        write_text(Path(args.out), buf.getvalue())
    else:
        sys.stdout.write(buf.getvalue())
    if args.paths:
        pbuf = io.StringIO()
        write_paths(answers, pbuf)
        write_text(Path(args.paths), pbuf.getvalue())
    ok, opt = int(answers.success.sum()), int((answers.success & (answers.lengths == answers.optimal)).sum())
    print(f"{len(answers.queries)} queries: {ok} solved, {opt} optimal, "
          f"{answers.seconds.sum():.3f} s planning", file=sys.stderr)
    return 0


def lorr_command(args) -> int:
    """``lorr``: run a LoRR problem into --out (``lorr.json`` and the run files), or ``lorr validate``."""
    if args.problem == "validate":
        return lorr_validate_command(args)
    if args.output or args.problem_file:
        raise InputError("lorr: OUTPUT.json and --problem go with 'lorr validate'; to run a problem: "
                         "lorr PROBLEM.json --steps N")
    if args.steps is None:
        raise InputError("lorr: --steps N is needed (the 2023 instances run 500 to 5,000 timesteps)")
    if args.plan_limit_s is not None and not args.plan_limit_s > 0:
        raise InputError(f"--plan-limit-s: expected a positive number of seconds, got {args.plan_limit_s:g}")
    from .lorr.run import lorr_outputs, lorr_scenario
    from .simulation import build_layout
    check_policy_names(args.routing)
    scenario = lorr_scenario(args.problem, args.steps, args.routing, args.seed)
    layout = build_layout(scenario)
    out = Path(args.out) if args.out else default_out("lorr", Path(args.problem).stem)
    with staged(out) as tmp:
        result = write_run(scenario, layout, tmp, report=args.report)
        run = lorr_outputs(scenario, result, tmp, args.plan_limit_s)
    s, cpu = run.plan_stats(), run.plan_stats(cpu=True)
    late = f", {run.late} timesteps late (every robot waited)" if args.plan_limit_s else ""
    print(f"{scenario.name}: {run.replay.finished} tasks finished in {run.steps} timesteps by "
          f"{scenario.robots.count} robots ({args.routing}){late}; time per tick {s['mean'] * 1e3:.1f} ms mean, "
          f"{s['p99'] * 1e3:.1f} ms p99, {s['max'] * 1e3:.1f} ms max (CPU {cpu['mean'] * 1e3:.1f} ms mean, "
          f"{cpu['max'] * 1e3:.1f} ms max)")
    print(out / "lorr.json")
    return 0


def lorr_validate_command(args) -> int:
    """``lorr validate``: replay an output on its problem; exit 0 valid, 3 invalid."""
    if not args.output or not args.problem_file:
        raise InputError("lorr validate: needs OUTPUT.json and --problem PROBLEM.json")
    from .lorr.validate import validate
    verdict = validate(args.output, args.problem_file)
    print(f"{args.output}: {verdict.summary()}")
    print(verdict.replay.finished)
    return 0 if verdict.valid else 3
