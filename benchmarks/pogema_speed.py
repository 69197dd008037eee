"""Whole simulation runs against pogema stepping random agents, on two MovingAI warehouse maps.

Headline, per map: our robot moves per wall second of a whole ``simulate()``
(building the world, the kernel run, the event log on disk, the KPIs; process
start excluded: a brief run first loads the imports and compiled kernels)
divided by pogema's agent-steps per second of ``env.step`` with 100 agents
taking uniformly random actions on the same grid of free and blocked cells.
Target: >= 2.0 on each map.

Our run: ``scenarios/movingai.yaml`` on the map (``data/maps/``:
``warehouse-10-20-10-2-1``, 161x63, and ``warehouse-20-40-10-2-1``, 321x123)
with 100 robots, 10 humans, 10 stations (6 outbound, 4 inbound), an order
stream that keeps the fleet busy, for ``--duration`` simulated seconds, under
``--routing`` (default ``astar``; ``pibt`` or any name of the routing
catalogue). pogema's grid is the one we simulate (``build_layout(...).free``:
the derived layout blocks free pockets cut off from the main region).

pogema counts every agent's action as a step, a wait or a move blocked by an
obstacle or another agent included; its "moves" are the steps after which the
agent's position changed, the counterpart of our robot moves. Also printed:
our kernel run alone against pogema's moves (the like-for-like figure of
earlier releases), and each side per CPU second where the machine is shared.

pogema 1.4 pins old gymnasium and numpy releases, so it lives in a venv of its
own, ``.venv-pogema`` (``make bench`` creates it), and runs in a child process
(``benchmarks/pogema_worker.py``). The two alternate, round by round, in one
run so machine noise hits both alike; figures are medians over rounds, each
ratio the median of the per-round ratios.

    python benchmarks/pogema_speed.py [--quick] [--routing R] [--pogema-python PATH]
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import fmt, print_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MAPS = ("warehouse-10-20-10-2-1.map", "warehouse-20-40-10-2-1.map")
BASE = ROOT / "scenarios" / "movingai.yaml"
WORKER = Path(__file__).resolve().parent / "pogema_worker.py"
POGEMA_VENV = ROOT / ".venv-pogema"
TARGET = 2.0
AGENTS = 100


def scenario_sets(map_name: str, duration_s: float, routing: str) -> list[str]:
    """movingai.yaml on *map_name*: 100 robots, 10 humans, 10 stations, orders enough to keep the fleet busy."""
    return [f"layout.map={ROOT / 'data' / 'maps' / map_name}", f"robots.count={AGENTS}", "humans.count=10",
            "layout.outbound_stations=6", "layout.inbound_stations=4", "storage.skus=1000",
            "orders.outbound.rate_per_hour=1500", "orders.inbound.rate_per_hour=400",
            f"duration_s={duration_s}", "warmup_s=0", f"policies.routing={routing}"]


def ours(map_name: str, duration_s: float, routing: str) -> dict:
    """One whole simulate() of the scenario, its log on disk; robot moves per wall and per CPU second."""
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import simulate
    sc = load_scenario(BASE, scenario_sets(map_name, duration_s, routing))
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), time.process_time()
        result = simulate(sc, Path(tmp) / "events.parquet", progress=False)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    moves = result.kpis["travel_cells"]
    return {"robot_moves": moves, "wall_s": wall, "cpu_s": cpu, "run_s": result.run_s,
            "moves_per_s": moves / wall, "cpu_moves_per_s": moves / cpu, "run_moves_per_s": moves / result.run_s}


def write_map(map_name: str, path: Path) -> tuple[int, int, int]:
    """Write the simulated grid of *map_name* as rows of '.' and '#'; (width, height, free cells)."""
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import build_layout
    free = build_layout(load_scenario(BASE, scenario_sets(map_name, 60, "astar"))).free
    path.write_text("\n".join("".join("." if c else "#" for c in row) for row in free.tolist()) + "\n")
    return int(free.shape[1]), int(free.shape[0]), int(free.sum())


def pogema_python(explicit: str | None) -> Path:
    """The pogema venv's python: --pogema-python, $POGEMA_PYTHON, or .venv-pogema."""
    return Path(explicit or os.environ.get("POGEMA_PYTHON") or POGEMA_VENV / "bin" / "python")


def pogema_missing(python: Path) -> str | None:
    """Why *python* cannot run the worker, or None if it can import pogema."""
    if not python.exists():
        return f"{python} not found"
    probe = subprocess.run([str(python), "-c", "import pogema"], capture_output=True, text=True)
    if probe.returncode:
        last = (probe.stderr.strip().splitlines() or ["import failed"])[-1]
        return f"{python} cannot import pogema: {last}"
    return None


def run_pogema(python: Path, map_path: Path, steps: int, seed: int) -> dict:
    """One worker run in pogema's venv; its JSON line as a dict, with its CPU seconds."""
    cmd = [str(python), str(WORKER), str(map_path), "--agents", str(AGENTS),
           "--steps", str(steps), "--seed", str(seed)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode:
        raise RuntimeError(f"pogema worker failed ({proc.returncode}): {' '.join(cmd)}\n{proc.stderr}")
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("{")]
    if not lines:
        raise RuntimeError(f"pogema worker printed no JSON line:\n{proc.stdout}\n{proc.stderr}")
    return json.loads(lines[-1])


def race(python: Path, map_name: str, args, duration: float, steps: int, rounds: int) -> dict:
    """Alternating rounds of ours and pogema on *map_name*; medians and per-round ratios."""
    with tempfile.TemporaryDirectory() as tmp:
        map_path = Path(tmp) / "grid.map"
        width, height, n_free = write_map(map_name, map_path)
        print(f"simulation vs pogema: {map_name} ({width}x{height}, {n_free:,} free cells); {rounds} round(s) of "
              f"ours ({duration / 3600:g} simulated h, {AGENTS} robots, 10 humans, 10 stations, routing "
              f"{args.routing}) and pogema ({steps:,} steps x {AGENTS} random agents), alternating", flush=True)
        pairs = []
        for r in range(rounds):
            pair = {}
            for who in (("ours", "pogema") if r % 2 == 0 else ("pogema", "ours")):
                pair[who] = (ours(map_name, duration, args.routing) if who == "ours"
                             else run_pogema(python, map_path, steps, args.seed + r))
            pairs.append(pair)
    med = statistics.median
    whole = [p["ours"]["moves_per_s"] / p["pogema"]["steps_per_s"] for p in pairs]
    fig = {"map": map_name, "width": width, "height": height, "rounds": rounds, "pairs": pairs,
           "ratio_whole_to_steps": med(whole), "ratios_whole_to_steps": whole,
           "ratio_cpu_whole_to_steps": med(p["ours"]["cpu_moves_per_s"] / p["pogema"]["steps_per_cpu_s"]
                                           for p in pairs),
           "ratio_kernel_to_moves": med(p["ours"]["run_moves_per_s"] / p["pogema"]["moves_per_s"] for p in pairs),
           "ours_moves_per_s": med(p["ours"]["moves_per_s"] for p in pairs),
           "ours_cpu_moves_per_s": med(p["ours"]["cpu_moves_per_s"] for p in pairs),
           "ours_run_moves_per_s": med(p["ours"]["run_moves_per_s"] for p in pairs),
           "pogema_steps_per_s": med(p["pogema"]["steps_per_s"] for p in pairs),
           "pogema_steps_per_cpu_s": med(p["pogema"]["steps_per_cpu_s"] for p in pairs),
           "pogema_moves_per_s": med(p["pogema"]["moves_per_s"] for p in pairs),
           "pogema_version": pairs[0]["pogema"]["pogema_version"]}
    fig["meets_target"] = fig["ratio_whole_to_steps"] >= TARGET
    return fig


def report(fig: dict) -> None:
    verdict = "" if fig["meets_target"] else " -- BELOW TARGET"
    spread = (f"; rounds {', '.join(f'{x:.2f}' for x in fig['ratios_whole_to_steps'])}"
              if fig["rounds"] > 1 else "")
    print_figure(f"simulation vs pogema, {fig['map']}, whole run / pogema agent steps",
                 f"ratio {fig['ratio_whole_to_steps']:.2f}", "",
                 f"ours {fmt(fig['ours_moves_per_s'])} robot moves/s (whole simulate(), "
                 f"{fmt(fig['ours_cpu_moves_per_s'])} per CPU s), pogema {fig['pogema_version']} "
                 f"{fmt(fig['pogema_steps_per_s'])} agent steps/s in env.step; target >= {TARGET:.1f}{verdict}{spread}")
    print_figure(f"simulation vs pogema, {fig['map']}, per CPU second, whole run / pogema agent steps",
                 f"ratio {fig['ratio_cpu_whole_to_steps']:.2f}", "",
                 f"ours {fmt(fig['ours_cpu_moves_per_s'])}, pogema {fmt(fig['pogema_steps_per_cpu_s'])} per CPU s")
    print_figure(f"simulation vs pogema, {fig['map']}, kernel run alone / pogema moves",
                 f"ratio {fig['ratio_kernel_to_moves']:.2f}", "",
                 f"ours {fmt(fig['ours_run_moves_per_s'])} robot moves/s, pogema {fmt(fig['pogema_moves_per_s'])} "
                 f"moves/s")


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one short round per map")
    ap.add_argument("--routing", default="astar", help="our routing policy (default astar; e.g. pibt)")
    ap.add_argument("--maps", default=",".join(MAPS), help=f"maps under data/maps (default {','.join(MAPS)})")
    ap.add_argument("--duration", type=float, help="our simulated seconds per round (default 3600, quick 900)")
    ap.add_argument("--steps", type=int, help="pogema steps per round (default 2000, quick 300)")
    ap.add_argument("--rounds", type=int, help="alternating rounds (default 3, quick 1)")
    ap.add_argument("--seed", type=int, default=0, help="pogema seed of the first round (then +1 each)")
    ap.add_argument("--pogema-python", help="python of a venv with pogema 1.4 (default .venv-pogema)")
    args = ap.parse_args(argv)
    from warehouse_ops.catalogue import ROUTING
    if args.routing not in ROUTING:
        print(f"simulation vs pogema: skipped, routing {args.routing!r} is not registered "
              f"(known: {', '.join(ROUTING.names())})", flush=True)
        return {}
    q = args.quick
    duration = args.duration or (900.0 if q else 3600.0)
    steps = args.steps or (300 if q else 2000)
    rounds = args.rounds or (1 if q else 3)
    python = pogema_python(args.pogema_python)
    why = pogema_missing(python)
    if why:
        print(f"simulation vs pogema: skipped, {why}; create the venv with `make bench`, or by hand: "
              f"python3 -m venv .venv-pogema && .venv-pogema/bin/pip install pogema==1.4.0", flush=True)
        return {}
    maps = args.maps.split(",")
    ours(maps[0], 60.0, args.routing)  # imports and compiled kernels loaded: process start, not timed
    figures = {}
    for name in maps:
        figures[name] = race(python, name, args, duration, steps, rounds)
        report(figures[name])
    return {"routing": args.routing, "target_ratio": TARGET, "duration_s": duration, "pogema_steps": steps,
            "maps": figures, "meets_target": all(f["meets_target"] for f in figures.values())}


if __name__ == "__main__":
    main()
