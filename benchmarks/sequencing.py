"""Pick sequencing against the optimum, and what batching changes.

Figures:

* on 200 random trips of 1 to 8 picks on ``medium.yaml``'s floor (a random
  free start cell, random slot access cells, a random outbound station): the
  mean of (sequenced length / brute-force optimal length) - 1, which must be at
  most 5%, the worst trip, and the time per trip of each;
* ``small.yaml`` and ``medium.yaml`` with ``line``, ``order`` and ``wave``
  batching (one seed, tote of 4, waves every 120 s): orders/h, travel per
  line and lines per trip;
* the simulator's robot moves per wall second on ``medium.yaml`` with
  ``order`` batching over ``line`` (kernel run alone, as ``sim_speed.py``),
  the median of 3 alternating rounds of 1 simulated hour; also per CPU
  second of the whole ``simulate()``, which the machine's other load skews less.

``--quick``: 50 trips, small.yaml for 15 simulated minutes, no speed figure.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import print_figure  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
TARGET_GAP = 0.05
MODES = {"line": [], "order": ["robots.tote_capacity=4"],
         "wave": ["robots.tote_capacity=4", "orders.wave_s=120"]}


def random_trips(n: int, most: int, seed: int = 1):
    """*n* trips on medium.yaml's floor: (start, stops, station cell) and its distance function."""
    from warehouse_ops.distances import DistanceMaps
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import build_layout
    from warehouse_ops.storage import Storage
    layout = build_layout(load_scenario(SCENARIOS / "medium.yaml"))
    maps = DistanceMaps(layout.free)
    access = sorted({s.access for s in Storage(layout).slots})
    free = [(int(x), int(y)) for y, x in np.argwhere(layout.free)]
    stations = layout.stations_of("outbound")
    rng = np.random.default_rng(seed)
    trips = []
    for _ in range(n):
        stops = [access[i] for i in rng.choice(len(access), int(rng.integers(1, most + 1)), replace=False)]
        trips.append((free[int(rng.integers(len(free)))], stops, stations[int(rng.integers(len(stations)))].cells[0]))
    return trips, maps.distance


def gaps(n: int, most: int = 8) -> dict:
    """Sequenced vs optimal open-path lengths over *n* random trips."""
    from warehouse_ops.sequencing import anneal, brute_force, matrix, path_length
    trips, distance = random_trips(n, most)
    out, heur_s, brute_s = [], 0.0, 0.0
    for start, stops, end in trips:
        dist = matrix(start, stops, end, distance)
        t0 = time.perf_counter()
        order = anneal(dist)
        t1 = time.perf_counter()
        best = brute_force(dist)
        brute_s += time.perf_counter() - t1
        heur_s += t1 - t0
        out.append(path_length(order, dist) / max(1, path_length(best, dist)) - 1)
    gap = np.array(out)
    return {"mean": float(gap.mean()), "worst": float(gap.max()), "optimal_share": float((gap == 0).mean()),
            "heuristic_ms": heur_s / n * 1e3, "brute_ms": brute_s / n * 1e3}


def batching(scenario: str, duration_s: float) -> dict:
    """orders/h, travel per line and lines per trip of each batching mode."""
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import simulate
    out = {}
    for mode, extra in MODES.items():
        sc = load_scenario(SCENARIOS / scenario, [f"duration_s={duration_s}", f"orders.batching={mode}", *extra])
        result = simulate(sc, progress=False)
        k = result.kpis
        out[mode] = {"throughput": k["throughput_per_hour"], "travel_per_line": k["travel_per_line"],
                     "lines_per_trip": k["lines_per_trip"]}
    return out


def speed_ratios(rounds: int, duration_s: float) -> dict[str, list[float]]:
    """``order`` over ``line`` batching on medium.yaml, per alternating round: robot moves per wall second of the
    kernel run (``wall``), and per CPU second of this process over the whole ``simulate()`` (``cpu``: what a
    shared machine's other load does not skew)."""
    from warehouse_ops.scenario import load_scenario
    from warehouse_ops.simulation import simulate
    out: dict[str, list[float]] = {"wall": [], "cpu": []}
    for _ in range(rounds):
        rate: dict[str, dict[str, float]] = {"wall": {}, "cpu": {}}
        for mode in ("line", "order"):
            sc = load_scenario(SCENARIOS / "medium.yaml", [f"duration_s={duration_s}", f"orders.batching={mode}",
                                                           *MODES[mode]])
            cpu = time.process_time()
            result = simulate(sc, progress=False)
            cpu = time.process_time() - cpu
            rate["wall"][mode] = result.kpis["travel_cells"] / result.run_s
            rate["cpu"][mode] = result.kpis["travel_cells"] / cpu
        for key, r in rate.items():
            out[key].append(r["order"] / r["line"])
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trips", type=int, default=200)
    ap.add_argument("--quick", action="store_true", help="50 trips, one short batching run, no speed figure")
    args = ap.parse_args(argv)
    g = gaps(50 if args.quick else args.trips)
    print_figure("pick sequencing, mean excess over the optimum", f"{g['mean']:.2%}", "",
                 f"target at most {TARGET_GAP:.0%}; {50 if args.quick else args.trips} random trips of 1-8 picks on "
                 f"medium.yaml; optimal on {g['optimal_share']:.0%} of them")
    print_figure("pick sequencing, worst trip", f"{g['worst']:.1%}", "over the optimum")
    print_figure("pick sequencing, time per trip", g["heuristic_ms"], "ms",
                 f"networkx simulated annealing; brute force {g['brute_ms']:.0f} ms")
    out = {"gaps": g}
    runs = (("small.yaml", 900.0),) if args.quick else (("small.yaml", 3600.0), ("medium.yaml", 3600.0))
    for scenario, duration in runs:
        res = batching(scenario, duration)
        out[scenario] = res
        for mode, r in res.items():
            print_figure(f"batching {mode}, {scenario} {duration / 3600:g} h", r["throughput"], "orders/h",
                         f"travel per line {r['travel_per_line']:.1f} cells, {r['lines_per_trip']:.2f} lines per "
                         f"trip")
    if not args.quick:
        ratios = speed_ratios(3, 3600.0)
        for key, what in (("wall", "per wall second of the kernel run"), ("cpu", "per CPU second of simulate()")):
            print_figure(f"simulation speed, medium.yaml, order vs line batching, {key}",
                         float(np.median(ratios[key])), "x", f"robot moves {what}, median of 3 alternating rounds "
                         f"of 1 simulated h: {', '.join(f'{r:.2f}' for r in ratios[key])}")
        out["speed_ratio"] = ratios
    if g["mean"] > TARGET_GAP:
        print(f"pick sequencing misses its target: {g['mean']:.2%} > {TARGET_GAP:.0%}", flush=True)
        sys.exit(1)
    return out


if __name__ == "__main__":
    main()
