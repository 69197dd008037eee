"""Bounded work for every input: each resource bomb ends in exit 2, one clear line naming the file, key or
line and the limit, within the time bound and under 1 GB, and earlier outputs stay as they were.

The bombs run in a fresh process (``bomb``), which reports its own peak memory; the cheaper cases run in-process.
"""
from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import bad_input, run_cli

from warehouse_ops import limits
from warehouse_ops.errors import InputError
from warehouse_ops.generate import layout_size
from warehouse_ops.layout import parse_layout_text
from warehouse_ops.scenario import GenerateConfig

SECONDS = 10.0
"""each bomb must end within this much CPU time, interpreter start included (the issue's bound; typical runs take
0.5-2 s); the wall clock only guards against a hang (WALL_SECONDS), since a shared machine's load inflates it"""
WALL_SECONDS = 60.0
MEGABYTES = 1024
WRAPPER = ("import sys; from warehouse_ops.cli import main; code = main(sys.argv[1:]); "
           "peak = next(ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')); "
           "print(f'maxrss_kb={peak}', file=sys.stderr); sys.exit(code)")
"""runs the CLI and reports the process's own peak memory (VmHWM starts afresh at exec; ru_maxrss would count
the forking pytest worker's)"""

LAYOUT = "##########\n#P.......#\n#..RR.RR.#\n#........#\n#..RR.RR.#\n#.......D#\n##########\n"
BASE = ("name: base\nduration_s: 60\nlayout:\n  text: |\n" + "".join(f"    {ln}\n" for ln in LAYOUT.splitlines())
        + "  slot_capacity: 10\nstorage:\n  skus: 5\nrobots:\n  count: 2\n")
"""a small valid scenario (lines 1-13); tests append sections it does not have"""


def bomb(tmp_path: Path, *argv, env: dict | None = None) -> str:
    """Run the CLI in a fresh process: exit 2, one message line, no traceback, within SECONDS and MEGABYTES."""
    started, before = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = subprocess.run([sys.executable, "-c", WRAPPER, *map(str, argv)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120, env={**os.environ, **(env or {})})
    seconds, after = time.perf_counter() - started, resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    *lines, rss = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and len(lines) == 1 and lines[0].startswith("warehouse-ops: error: "), lines
    assert cpu < SECONDS and seconds < WALL_SECONDS, f"{cpu:.1f} s of CPU, {seconds:.1f} s wall: {lines[0]}"
    megabytes = int(rss.removeprefix("maxrss_kb=")) / 1024
    assert megabytes < MEGABYTES, f"{megabytes:.0f} MB: {lines[0]}"
    return lines[0]


@pytest.fixture
def earlier(tmp_path) -> Path:
    """An output folder holding an earlier run's file: every bomb below writes there and must leave it as it was."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "kpis.json").write_text('{"orders_completed": 7}\n')
    return out


def untouched(out: Path) -> bool:
    return sorted(p.name for p in out.iterdir()) == ["kpis.json"] and \
        (out / "kpis.json").read_text() == '{"orders_completed": 7}\n'


def scenario(tmp_path: Path, extra: str = "", name: str = "s.yaml", base: str = BASE) -> Path:
    path = tmp_path / name
    path.write_text(base + extra)
    return path


# --------------------------------------------------------------------------- 1. grids

def test_a_multi_million_cell_movingai_map_is_refused_from_its_header(tmp_path, earlier):
    (tmp_path / "big.map").write_text("type octile\nheight 3000\nwidth 3000\nmap\n" + ("." * 3000 + "\n") * 3000)
    sc = scenario(tmp_path, base="name: big\nlayout:\n  map: big.map\n")
    msg = bomb(tmp_path, "run", sc, "--out", earlier)
    assert "big.map: the map's header says 3,000 x 3,000 cells: 9,000,000 is above the limit of 1,048,576 cells" \
        in msg and "WAREHOUSE_OPS_LIMITS=grid_cells=" in msg
    assert untouched(earlier)
    (tmp_path / "pairs.csv").write_text("sx,sy,gx,gy\n0,0,1,1\n")
    assert "9,000,000 is above the limit" in bomb(tmp_path, "route", "--map", "big.map", "--pairs", "pairs.csv")


def test_a_multi_million_cell_layout_text_is_refused_from_lines_times_width(tmp_path, earlier):
    (tmp_path / "big.txt").write_text(("P" + "." * 2999 + "\n") * 3000)
    sc = scenario(tmp_path, base="name: big\nlayout:\n  map: big.txt\n")
    assert "big.txt: the layout is 3,000 x 3,000 cells: 9,000,000 is above" in bomb(tmp_path, "run", sc, "--out", earlier)
    assert untouched(earlier)


def test_a_file_of_millions_of_one_cell_lines_is_refused_before_reading_them(tmp_path):
    (tmp_path / "tall.txt").write_text("P\n" * 2_000_000)
    msg = bomb(tmp_path, "route", "--map", "tall.txt", "--pairs", "none.csv")
    assert "tall.txt: lines (a grid has at least one cell a line): 2,000,001 is above" in msg


def test_file_size_is_checked_before_reading(tmp_path, monkeypatch, capsys):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    (tmp_path / "p.csv").write_text("sx,sy,gx,gy\n0,0,1,1\n")
    monkeypatch.setenv(limits.ENV, "file_bytes=20")
    err = bad_input(capsys, "route", "--map", tmp_path / "m.map", "--pairs", tmp_path / "p.csv")
    assert f"{tmp_path / 'm.map'}: file size: 41 is above the limit of 20 bytes (WAREHOUSE_OPS_LIMITS=file_bytes" in err


def test_the_largest_allowed_grid_validates_in_seconds():
    """A generated 1023 x 1023 warehouse (625,600 slots, 60 stations), just within the default limit."""
    config = GenerateConfig(rack_rows=340, rack_blocks=92, front_width=5, outbound_stations=40, inbound_stations=20)
    width, height = layout_size(config)
    assert width * height <= limits.value("grid_cells") < (width + 11) * height
    from warehouse_ops.generate import generate_layout_text
    text = generate_layout_text(config)
    started, cpu = time.perf_counter(), time.process_time()
    layout = parse_layout_text(text, "big")
    assert time.process_time() - cpu < 15  # about 2 s of CPU here
    assert time.perf_counter() - started < 60  # wall: other work may share the cores
    assert len(layout.slots) == 625_600 and len(layout.stations) == 60
    with pytest.raises(InputError, match="layout.generate: the grid would be 1,034 x 1,023 cells"):
        from warehouse_ops.scenario import scenario_from_dict
        scenario_from_dict({"layout": {"generate": {**config.model_dump(), "rack_blocks": 93}}}, "s.yaml")


# --------------------------------------------------------------------------- 2. durations and floats

@pytest.mark.parametrize("value, words", [
    (".inf", "Input should be a finite number"), (".nan", "Input should be a finite number"),
    ("1e300", "1e+300 is above the limit of 2,592,000 simulated seconds"),
])
def test_the_simulated_duration_is_finite_and_bounded(tmp_path, earlier, value, words):
    sc = scenario(tmp_path, base=BASE.replace("duration_s: 60", f"duration_s: {value}"))
    msg = bomb(tmp_path, "run", sc, "--out", earlier)
    assert f"{sc}, line 2: key duration_s: {words}" in msg
    assert untouched(earlier)


def test_duration_flag_inf_names_the_flag(tmp_path, capsys):
    err = bad_input(capsys, "run", scenario(tmp_path), "--duration", "inf", "--out", tmp_path / "o")
    assert f"{tmp_path / 's.yaml'}, --duration inf: key duration_s: Input should be a finite number" in err


@pytest.mark.parametrize("extra, key", [
    ("warmup_s: .inf\n", "warmup_s"), ("humans:\n  speed: .nan\n", "humans.speed"),
    ("humans:\n  pause_s: [1, .inf]\n", "humans.pause_s.1"), ("stations:\n  pick_service_s: .inf\n", "stations.pick_service_s"),
    ("orders:\n  outbound:\n    period_s: .inf\n", "orders.outbound.period_s"),
    ("safety:\n  response_s: .nan\n  brake_decel: 1\n", "safety.response_s"),
])
def test_every_float_field_refuses_inf_and_nan(tmp_path, capsys, extra, key):
    err = bad_input(capsys, "run", scenario(tmp_path, extra), "--out", tmp_path / "o")
    assert f"key {key}: Input should be a finite number" in err


# --------------------------------------------------------------------------- 3. absurd sizes

ABSURD = {  # the scenario (BASE with a change), the key named, what the message says
    "skus": (BASE.replace("skus: 5", "skus: 1000000000"), "storage.skus", "1,000,000,000 is above the limit of 100,000 SKUs"),
    "humans": (BASE + "humans:\n  count: 1000000000\n", "humans.count", "1,000,000,000 is above the limit of 10,000 humans"),
    "generate": ("name: gen\nlayout:\n  generate:\n    rack_rows: 1000000000\n", "layout.generate",
                 "the grid would be 51 x 3,000,000,003 cells: 153,000,000,153 is above the limit of 1,048,576 cells"),
    "slot capacity": (BASE.replace("slot_capacity: 10", "slot_capacity: 1000000000000000000000000000000"),
                      "layout.slot_capacity", "1,000,000,000,000,000,000,000,000,000,000 is above the limit of "
                      "1,000,000 units"),
    "rate x duration": (BASE + "orders:\n  outbound:\n    rate_per_hour: 1e12\n", "orders.outbound.rate_per_hour",
                        "1e+12 orders/h (peak factor 1) and 20 deliveries/h over duration_s 60 s expect "
                        "16,666,666,667 is above the limit of 1,000,000 orders"),
    "open orders": (BASE + "orders:\n  mode: backlog\n  backlog:\n    open_orders: 1000000000\n",
                    "orders.backlog.open_orders", "1,000,000,000 is above the limit of 100,000 open orders"),
    "delivery size": (BASE + "orders:\n  inbound:\n    qty_mean: 1e300\n", "orders.inbound.qty_mean",
                      "1e+300 is above the limit of 1,000,000 units"),
    "protective formula": (BASE + "safety:\n  response_s: 1\n  brake_decel: 1e-300\n", "safety.response_s",
                           "the formula gives a protective distance of 5e+299 is above the limit of 100 cells"),
    "reserve window": (BASE + "policies:\n  reserve:\n    window: 1000000000\n", "policies.reserve.window",
                       "1,000,000,000 is above the limit of 10,000 ticks"),
    "speed": (BASE + "humans:\n  speed: 1e9\n", "humans.speed",
              "1e+09 cells/s is a move every 1e-09 s: 1e-09 is below the limit of 0.001 s"),
    "seed": (BASE + "seed: 100000000000000000000\n", "seed", "Input should be less than or equal to 9223372036854775807"),
}


@pytest.mark.parametrize("text, key, words", ABSURD.values(), ids=list(ABSURD))
def test_absurd_sizes_name_the_file_line_key_and_limit(tmp_path, earlier, text, key, words):
    sc = scenario(tmp_path, base=text)
    line = 0
    for part in key.split("."):  # each part's line, after its section's
        line = next(n for n, ln in enumerate(text.splitlines(), 1) if n > line and ln.strip().startswith(part + ":"))
    msg = bomb(tmp_path, "run", sc, "--out", earlier)
    assert f"{sc}, line {line}: key {key}: {words}" in msg, msg
    assert untouched(earlier)


def test_robot_count_over_the_limit_and_its_override(tmp_path, capsys, monkeypatch):
    sc = scenario(tmp_path)
    err = bad_input(capsys, "run", sc, "--set", "robots.count=60000", "--out", tmp_path / "o")
    assert err.strip() == (f"warehouse-ops: error: {sc}, --set robots.count=60000: key robots.count: 60,000 is above "
                           f"the limit of 20,000 robots (WAREHOUSE_OPS_LIMITS=robots=... raises it)")
    monkeypatch.setenv(limits.ENV, "robots=100000, grid_cells=4_000_000")
    err = bad_input(capsys, "run", sc, "--set", "robots.count=60000", "--out", tmp_path / "o")
    assert "the layout has room for" in err  # past the limit, the layout itself is what is too small


@pytest.mark.parametrize("setting, words", [
    ("robots=abc", "WAREHOUSE_OPS_LIMITS: robots=abc: expected a whole number"),
    ("robot=5", "WAREHOUSE_OPS_LIMITS: 'robot=5': expected NAME=VALUE with NAME one of grid_cells"),
    ("robots=0", "WAREHOUSE_OPS_LIMITS: robots=0: must be above 0"),
    ("robots", "expected NAME=VALUE"),
])
def test_a_bad_limits_override_is_itself_exit_2(tmp_path, capsys, monkeypatch, setting, words):
    monkeypatch.setenv(limits.ENV, setting)
    assert words in bad_input(capsys, "run", scenario(tmp_path), "--out", tmp_path / "o")


def test_zones_are_bounded(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(limits.ENV, "zones=1")
    zones = "humans:\n  zones:\n    - {x0: 1, y0: 1, x1: 3, y1: 3}\n    - {x0: 4, y0: 1, x1: 6, y1: 3}\n"
    err = bad_input(capsys, "run", scenario(tmp_path, zones), "--out", tmp_path / "o")
    assert "line 18: key humans.zones: its entries: 2 is above the limit of 1 zones" in err


def test_replications_are_bounded_before_anything_runs(tmp_path, earlier):
    msg = bomb(tmp_path, "compare", scenario(tmp_path), "--routing", "astar", "--replications", "1000000000",
               "--out", earlier)
    assert "--replications 1000000000: 1,000,000,000 is above the limit of 1,000 replications" in msg
    assert untouched(earlier)


@pytest.mark.parametrize("body, words", [
    ("parameters:\n  duration_s: {start: 1, stop: 1e9, step: 1e-9}\n",
     "line 3: key parameters.duration_s: the range's values: 1e+18 is above the limit of 10,000 points"),
    ("parameters:\n  robots.count: {start: 0, stop: 100, step: 1}\n  humans.count: {start: 0, stop: 100, step: 1}\n"
     "seeds: [1, 2, 3]\n", "the grid's points (1 x 1 x 1 x 3 x 101 x 101: scenarios x routing x slotting x seeds x "
     "each parameter's values): 30,603 is above the limit of 10,000 points"),
    ("seeds: {start: 0, stop: 1000000000000, step: 1}\n", "key seeds: the range's values: 1,000,000,000,001 is above"),
])
def test_sweep_grids_are_bounded_before_any_point_is_built(tmp_path, earlier, body, words):
    scenario(tmp_path, name="base.yaml")
    (tmp_path / "sw.yaml").write_text("scenario: base.yaml\n" + body)
    msg = bomb(tmp_path, "sweep", "sw.yaml", "--out", earlier)
    assert "sw.yaml" in msg and words in msg, msg
    assert untouched(earlier)


def test_the_largest_allowed_sweep_validates_in_seconds(tmp_path):
    from warehouse_ops.sweep import load_sweep
    scenario(tmp_path, name="base.yaml")
    (tmp_path / "sw.yaml").write_text("scenario: base.yaml\nparameters:\n  robots.count: {start: 1, stop: 100, step: 1}\n"
                                      "seeds: {start: 1, stop: 100, step: 1}\n")
    started = time.perf_counter()
    assert len(load_sweep(tmp_path / "sw.yaml").points) == 10_000
    assert time.perf_counter() - started < 60  # about 5 s here: each point is validated and hashed


# --------------------------------------------------------------------------- 4. replay logs

def _replay(tmp_path: Path, rows: int, skus: int) -> Path:
    with open(tmp_path / "log.csv", "w") as f:
        f.write("t,order,sku,qty,kind\n")
        f.writelines(f"0,o1,sku-{i % skus:04d},1,outbound\n" for i in range(rows))
    return scenario(tmp_path, "orders:\n  mode: replay\n  replay:\n    file: log.csv\n",
                    base=BASE.replace("skus: 5", f"skus: {skus}"))


@pytest.mark.parametrize("rows, words", [
    (100_000, "log.csv, line 1002: order o1 has more than 1,000 lines per order, the limit "
              "(WAREHOUSE_OPS_LIMITS=order_lines=... raises it)"),
    (1_000_000, "log.csv: order log rows (one a line after the header): 1,000,000 is above the limit of 500,000 rows"),
])
def test_one_order_of_a_million_lines_stops_at_a_limit(tmp_path, earlier, rows, words):
    sc = _replay(tmp_path, rows, 100_000)
    assert words in bomb(tmp_path, "run", sc, "--out", earlier)
    assert untouched(earlier)


def test_duplicate_skus_in_a_long_order_are_found_in_linear_time(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv(limits.ENV, "order_lines=1000000")
    sc = _replay(tmp_path, 200_000, 100_000)  # sku-0000 comes back on line 100,002
    started = time.process_time()
    err = bad_input(capsys, "run", sc, "--out", tmp_path / "o")
    assert "log.csv, line 100002: sku sku-0000 appears twice in order o1" in err
    assert time.process_time() - started < SECONDS  # CPU: a busy machine does not inflate it


def test_replay_rows_and_unreadable_rows(tmp_path, capsys, monkeypatch):
    sc = _replay(tmp_path, 50, 100)
    monkeypatch.setenv(limits.ENV, "csv_rows=10")
    err = bad_input(capsys, "run", sc, "--out", tmp_path / "o")
    assert "log.csv: order log rows (one a line after the header): 50 is above the limit of 10 rows" in err
    monkeypatch.delenv(limits.ENV)
    (tmp_path / "log.csv").write_text("t,order,sku,qty,kind\n0,o1,sku-0001,1," + "x" * 200_000 + "\n")
    err = bad_input(capsys, "run", sc, "--out", tmp_path / "o")
    assert "log.csv, line 2: not a readable CSV row (field larger than field limit" in err


# --------------------------------------------------------------------------- 5. YAML bombs

BILLION_LAUGHS = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + "".join(
    f"{c}: &{c} [{', '.join(['*' + p] * 9)}]\n" for p, c in zip("abcdefgh", "bcdefghi"))


def test_an_alias_bomb_in_a_sweep_parameter_is_refused_naming_the_file(tmp_path, earlier):
    scenario(tmp_path, name="base.yaml")
    (tmp_path / "sw.yaml").write_text("scenario: base.yaml\nlaughs:\n" + "".join(
        f"  {ln}\n" for ln in BILLION_LAUGHS.splitlines()) + "parameters:\n  description: [*i]\n")
    msg = bomb(tmp_path, "sweep", "sw.yaml", "--out", earlier)
    assert "sw.yaml, line 1: the document's size with its aliases expanded: 3,395,982,789 is above the limit of " \
           "10,000,000 nodes and characters" in msg
    assert untouched(earlier)


def test_an_alias_bomb_in_a_set_value_and_in_a_scenario(tmp_path, capsys):
    sc = scenario(tmp_path)
    value = "[" + ", ".join(["&a [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"] + ["*a"] * 8) + "]"
    value = "{" + ", ".join([f"k0: &b {value}"] + [f"k{i}: *b" for i in range(1, 10)]) + "}"
    with pytest.MonkeyPatch.context() as m:
        m.setenv(limits.ENV, "yaml_expanded=500")
        err = bad_input(capsys, "run", sc, "--set", f"description={value}", "--out", tmp_path / "o")
    assert "--set description=" in err and "aliases expanded: 1,931 is above the limit of 500" in err
    bad = scenario(tmp_path, "laughs:\n" + "".join(f"  {ln}\n" for ln in BILLION_LAUGHS.splitlines()), "b.yaml")
    err = bad_input(capsys, "run", bad, "--out", tmp_path / "o")
    assert f"{bad}, line 1: the document's size with its aliases expanded: " in err and "is above the limit" in err


def test_huge_and_deep_yaml_documents_stop_early(tmp_path, capsys):
    big = scenario(tmp_path, "description: [" + ", ".join(["1"] * 200_000) + "]\n", "big.yaml")
    started = time.process_time()
    err = bad_input(capsys, "run", big, "--out", tmp_path / "o")
    assert f"{big}, line 17: the document has more than 100,000 YAML nodes, the limit" in err
    assert time.process_time() - started < SECONDS  # CPU: a busy machine does not inflate it
    deep = scenario(tmp_path, "description: " + "[" * 150 + "]" * 150 + "\n", "deep.yaml")
    assert "nested more than 100 levels deep" in bad_input(capsys, "run", deep, "--out", tmp_path / "o")
    (tmp_path / "huge.yaml").write_text("name: x\n" + "#" * (5 * 2**20) + "\n")
    err = bad_input(capsys, "run", tmp_path / "huge.yaml", "--out", tmp_path / "o")
    assert "huge.yaml: file size: 5,242,889 is above the limit of 4,194,304 bytes" in err


def test_long_user_values_are_cut_in_messages(tmp_path, capsys):
    scenario(tmp_path, name="base.yaml")
    (tmp_path / "sw.yaml").write_text("scenario: base.yaml\nparameters:\n  robots.count: ['" + "x" * 100_000 + "']\n")
    err = bad_input(capsys, "sweep", tmp_path / "sw.yaml", "--out", tmp_path / "o")
    assert "(value 'xxxx" in err and len(err) < 1000


# --------------------------------------------------------------------------- 7. other files

def test_route_query_files_are_bounded(tmp_path, capsys, monkeypatch):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    (tmp_path / "p.csv").write_text("sx,sy,gx,gy\n" + "0,0,1,1\n" * 20)
    (tmp_path / "q.scen").write_text("version 1\n" + "0\tm.map\t3\t2\t0\t0\t1\t1\t2\n" * 20)
    monkeypatch.setenv(limits.ENV, "queries=10")
    err = bad_input(capsys, "route", "--map", tmp_path / "m.map", "--pairs", tmp_path / "p.csv")
    assert "p.csv: pairs rows (one a line after the header): 20 is above the limit of 10 queries" in err
    err = bad_input(capsys, "route", "--map", tmp_path / "m.map", "--scen", tmp_path / "q.scen")
    assert "q.scen: queries (one a line after the version line): 20 is above the limit of 10 queries" in err
    monkeypatch.delenv(limits.ENV)
    (tmp_path / "p.csv").write_text("sx,sy,gx,gy\n0,0,1," + "1" * 200_000 + "\n")
    err = bad_input(capsys, "route", "--map", tmp_path / "m.map", "--pairs", tmp_path / "p.csv")
    assert "p.csv, line 2: not a readable CSV row" in err


def test_lifelong_cells_are_bounded(tmp_path, capsys, monkeypatch):
    (tmp_path / "cells.csv").write_text("kind,x,y\n" + "goal,1,1\n" * 30)
    sc = scenario(tmp_path, "orders:\n  mode: lifelong\n  lifelong:\n    cells: cells.csv\n")
    monkeypatch.setenv(limits.ENV, "csv_rows=20")
    err = bad_input(capsys, "run", sc, "--out", tmp_path / "o")
    assert "cells.csv: cells CSV rows (one a line after the header): 30 is above the limit of 20 rows" in err


def test_policy_json_size_and_nesting(tmp_path, capsys, monkeypatch):
    folder = tmp_path / "policy"
    folder.mkdir()
    (folder / "policy.json").write_text("[" * 100_000 + "]" * 100_000)
    err = bad_input(capsys, "run", scenario(tmp_path), "--policy", folder, "--out", tmp_path / "o")
    assert "policy.json: not JSON" in err
    from warehouse_ops.inputfiles import read_json_object
    with pytest.raises(InputError, match="not valid JSON"):
        read_json_object(folder / "policy.json", "a policy")
    monkeypatch.setenv(limits.ENV, "file_bytes=1000")
    err = bad_input(capsys, "run", scenario(tmp_path), "--policy", folder, "--out", tmp_path / "o")
    assert "policy.json: file size: 200,000 is above the limit of 1,000 bytes" in err


# --------------------------------------------------------------------------- the table

def test_limits_in_force_follow_the_environment(monkeypatch):
    assert limits.value("robots") == 20_000
    monkeypatch.setenv(limits.ENV, "robots=5,time_step_s=0.01")
    assert limits.value("robots") == 5 and limits.value("time_step_s") == 0.01
    assert limits.breach("robots", 5) is None and "6 is above the limit of 5 robots" in limits.breach("robots", 6)
    assert "0.005 is below the limit of 0.01 s" in limits.breach("time_step_s", 0.005)


def test_a_run_at_the_limits_still_runs(tmp_path, capsys):
    code, out, err = run_cli(capsys, "run", scenario(tmp_path), "--no-report", "--out", tmp_path / "o")
    assert code == 0, err


def _fifo(tmp_path: Path) -> str:
    os.mkfifo(tmp_path / "pipe")
    return str(tmp_path / "pipe")


ENDLESS = {  # inputs a read would never finish (a device) or never get an answer from (a pipe)
    "a device as the map": lambda t: ["run", scenario(t, base="name: z\nlayout:\n  map: /dev/zero\n"), "--out", "out"],
    "a pipe as the map": lambda t: ["run", scenario(t, base=f"name: p\nlayout:\n  map: {_fifo(t)}\n"), "--out", "out"],
    "a device as the scenario": lambda t: ["run", "/dev/zero", "--out", "out"],
    "a folder as the scenario": lambda t: ["run", str(t), "--out", "out"],
    "a pipe as the replay log": lambda t: ["run", scenario(t, f"orders:\n  mode: replay\n  replay:\n    file: {_fifo(t)}\n"),
                                           "--out", "out"],
    "a device as route queries": lambda t: ["route", "--map", "/dev/zero", "--pairs", "/dev/zero"],
}


@pytest.mark.parametrize("argv", ENDLESS.values(), ids=list(ENDLESS))
def test_devices_pipes_and_folders_are_not_read_as_input(tmp_path, earlier, argv):
    message = bomb(tmp_path, *argv(tmp_path))
    assert "not a regular file" in message or "is a folder, not a file" in message, message
    assert untouched(earlier)
