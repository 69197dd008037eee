"""The ``warehouse-ops`` command line: parse, call, print, exit codes (0 ok, 1 internal, 2 bad input)."""
from __future__ import annotations

import argparse
import sys
import traceback

from .catalogue import ROUTING, SLOTTING
from .errors import InputError
from .parallel import EXECUTORS


class _Parser(argparse.ArgumentParser):
    """argparse that raises InputError instead of exiting."""

    def error(self, message):
        raise InputError(f"{self.prog}: {message}")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="warehouse-ops", description="Discrete-event warehouse simulator: "
                "order streams, robots, humans, A* and learned policies, KPI reports.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    routings, slottings = ", ".join(ROUTING.names()), ", ".join(SLOTTING.names())

    run = sub.add_parser("run", help="simulate one scenario and write its log, KPIs and report")
    run.add_argument("scenario", help="scenario YAML file")
    run.add_argument("--routing", help=f"routing policy: {routings} (overrides policies.routing)")
    run.add_argument("--slotting", help=f"slotting policy: {slottings} (overrides policies.slotting)")
    run.add_argument("--policy", action="append", default=[], metavar="DIR", help="folder of a trained policy (repeatable)")
    run.add_argument("--seed", type=int, help="root seed (overrides seed)")
    run.add_argument("--duration", type=float, metavar="SECONDS", help="simulated seconds (overrides duration_s)")
    run.add_argument("--out", help="output folder (default reports/run-<scenario name>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    run.add_argument("--no-report", action="store_true", help="skip report.html")

    compare = sub.add_parser("compare", help="run routing x slotting policies, N replications each, "
                             "with common random numbers; KPI tables with confidence intervals and a report")
    compare.add_argument("scenario", help="scenario YAML file")
    compare.add_argument("--routing", required=True, metavar="R1,R2,...", help=f"routing policies (the first is the baseline) of {routings}")
    compare.add_argument("--slotting", metavar="S1,S2,...", help=f"slotting policies of {slottings} (default: the scenario's)")
    compare.add_argument("--replications", type=int, default=5, metavar="N", help="replications per policy (default 5)")
    compare.add_argument("--seed", type=int, help="root seed of the replications (overrides seed)")
    compare.add_argument("--executor", default="local", choices=("local", "ray"), help="local (process pool, default) or ray (RAY_ADDRESS if set)")
    compare.add_argument("--out", help="output folder (default reports/compare-<scenario name>)")
    compare.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    compare.add_argument("--vary", metavar="KEY=V1,V2,...", help="also compare variants of the scenario, one per value "
                         "of KEY (the first is the baseline), e.g. orders.batching=line,order; not layout keys")
    compare.add_argument("--policy", action="append", default=[], metavar="DIR",
                         help="folder of a trained policy (repeatable); learned policies without one are trained and cached")

    train = sub.add_parser("train", help="train a learned policy (nav: the paper's navigation DQN; slotting: its "
                           "maximum-available-space Q-table; multi: its per-robot Q-tables)")
    train.add_argument("kind", choices=("nav", "slotting", "multi"), help="what to train")
    train.add_argument("--scenario", required=True, help="scenario YAML file (its grid is trained on)")
    train.add_argument("--seed", type=int, help="root seed (overrides seed)")
    train.add_argument("--episodes", type=int, metavar="N", help="most epochs (episodes) to train (default: nav 500, slotting 1000, multi 100)")
    train.add_argument("--out", help="output folder (default reports/train-<kind>-<scenario name>)")
    train.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override a scenario key (repeatable)")
    train.add_argument("--arg", action="append", default=[], metavar="KEY=VALUE",
                       help="override a training hyperparameter, a field of learning.dqn.Args (nav) or "
                       "learning.qslot.Args (slotting) or learning.qtables.Args (multi) (repeatable), "
                       "e.g. --arg solved=every-cell; nav with --arg mode=goal trains the routing policy dqn "
                       "(fields of learning.goal_dqn.GoalArgs)")
    train.add_argument("--init", metavar="DIR", help="start from the weights of a trained nav policy on the same map")

    route = sub.add_parser("route", help="answer path queries on a map")
    route.add_argument("--map", required=True, help="MovingAI .map or layout text file")
    src = route.add_mutually_exclusive_group(required=True)
    src.add_argument("--scen", help="MovingAI .scen file")
    src.add_argument("--pairs", help="CSV with header sx,sy,gx,gy")
    route.add_argument("--routing", default="astar", help=f"routing policy: {routings} (default astar)")
    route.add_argument("--policy", metavar="DIR", help="folder of a trained policy")
    route.add_argument("--out", help="CSV of results (default: stdout)")
    route.add_argument("--paths", metavar="JSONL", help="write each path as a JSON line")

    lorr = sub.add_parser("lorr", help="run a League of Robot Runners 2023 problem and write its output JSON "
                          "(lorr.json), or check an output: lorr validate OUTPUT.json --problem PROBLEM.json")
    lorr.add_argument("problem", metavar="PROBLEM.json|validate", help="the LoRR problem JSON to run, or validate")
    lorr.add_argument("output", nargs="?", metavar="OUTPUT.json", help="with validate: the output to check (or a "
                      "zip holding it)")
    lorr.add_argument("--problem", dest="problem_file", metavar="PROBLEM.json", help="with validate: its problem")
    lorr.add_argument("--steps", type=int, metavar="N", help="timesteps to run (the instances' own: "
                      "data/lorr2023/simulation_time.json)")
    lorr.add_argument("--routing", default="astar-reserve", help=f"routing policy on the tick grid: {routings} "
                      "(default astar-reserve)")
    lorr.add_argument("--seed", type=int, default=1, help="root seed (default 1)")
    lorr.add_argument("--plan-limit-s", type=float, metavar="SECONDS", help="LoRR's per-tick planning limit: a "
                      "tick over it makes every robot wait (off by default: runs repeat from their seed)")
    lorr.add_argument("--out", help="output folder (default reports/lorr-<problem name>)")
    lorr.add_argument("--report", action="store_true", help="also write report.html")

    sweep = sub.add_parser("sweep", help="run a grid of scenario x parameters x policies x seeds, resumably")
    sweep.add_argument("sweep", help="sweep YAML file")
    sweep.add_argument("--executor", choices=EXECUTORS, default="local",
                       help="local processes (default) or ray (RAY_ADDRESS if set, else a local Ray)")
    sweep.add_argument("--workers", type=int, metavar="N", help="points run at once (default: the machine's cores)")
    sweep.add_argument("--out", help="output folder (default reports/sweep-<sweep name>)")
    sweep.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="override a scenario key in every point (repeatable)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    try:
        args = build_parser().parse_args(argv)
        if args.command == "run":
            from .commands import run_command
            return run_command(args)
        if args.command == "compare":
            from .commands import compare_command
            return compare_command(args)
        if args.command == "train":
            from .commands import train_command
            return train_command(args)
        if args.command == "sweep":
            from .commands import sweep_command
            return sweep_command(args)
        if args.command == "lorr":
            from .commands import lorr_command
            return lorr_command(args)
        if args.command == "route":
            from .commands import route_command
            return route_command(args)
        raise InputError(f"unknown command {args.command!r}")
    except InputError as err:
        print(f"warehouse-ops: error: {err}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into e.g. head, which stopped reading
        sys.stderr.close()
        return 141
    except KeyboardInterrupt:
        print("warehouse-ops: interrupted", file=sys.stderr)
        return 130
    except Exception:
        traceback.print_exc()
        print("warehouse-ops: internal error (a bug: please report it with the command above)", file=sys.stderr)
        return 1


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
