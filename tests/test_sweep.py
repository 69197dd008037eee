"""Sweeps: the sweep file and its grid, bad input, results.parquet, local vs Ray, interrupt and resume."""
from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import pandas as pd
import pytest
import yaml
from helpers import bad_input, run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from warehouse_ops.cli import main
from warehouse_ops.scenario import load_scenario
from warehouse_ops.sweep import load_sweep, range_values, yaml_value
from warehouse_ops.sweep_run import POINT_FILES, execute, point_folder

ROOT = Path(__file__).resolve().parents[1]
SWEEPS = sorted((ROOT / "scenarios" / "sweeps").glob("*.yaml"))
QUICK = ROOT / "scenarios" / "sweeps" / "quick_robots.yaml"
SHORT = ["--set", "duration_s=20", "--set", "warmup_s=0"]  # the quick sweep, cut to seconds for the tests
WALL = ["wall_time_s"]


def short_sweep():
    return load_sweep(QUICK, SHORT[1::2])


def results(folder: Path) -> pd.DataFrame:
    return pd.read_parquet(folder / "results.parquet")


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The quick sweep, cut short, run once on local processes: (folder, its results)."""
    out = tmp_path_factory.mktemp("sweep-local")
    assert main(["sweep", str(QUICK), "--out", str(out), *SHORT]) == 0
    return out, results(out)


@pytest.mark.parametrize("path", SWEEPS, ids=[p.stem for p in SWEEPS])
def test_bundled_sweep_validates(path):
    assert path.read_text().startswith("#"), "each sweep opens with a comment saying what question it answers"
    sweep = load_sweep(path)
    cfg = sweep.config
    sizes = [len(v) for v in cfg.parameters.values()] + [len(cfg.policies.routing or [1]),
                                                         len(cfg.policies.slotting or [1]), len(cfg.seeds or [1])]
    assert len(sweep.points) == len(cfg.scenarios) * math.prod(sizes) >= 4
    assert len({p.id for p in sweep.points}) == len(sweep.points)
    assert all(list(p.parameters) == sweep.parameters for p in sweep.points)


def test_grid_is_parameters_by_policies_by_seeds(tmp_path, tiny_text):
    (tmp_path / "tiny.yaml").write_text(tiny_text())
    (tmp_path / "s.yaml").write_text(yaml.safe_dump({
        "scenario": "tiny.yaml", "duration_s": 100,
        "parameters": {"robots.count": {"start": 1, "stop": 2, "step": 1}, "humans.count": [0, 1]},
        "policies": {"routing": ["astar", "astar-reserve"]}, "seeds": [4, 5]}, sort_keys=False))
    sweep = load_sweep(tmp_path / "s.yaml")
    got = [(p.parameters["robots.count"], p.parameters["humans.count"], p.routing, p.seed) for p in sweep.points]
    assert got == list(itertools.product([1, 2], [0, 1], ["astar", "astar-reserve"], [4, 5]))
    assert {p.slotting for p in sweep.points} == {"emptiest"} and {p.scenario for p in sweep.points} == {"tiny"}
    last = load_scenario(sweep.points[-1].base, sweep.points[-1].overrides)
    assert (last.duration_s, last.robots.count, last.humans.count, last.policies.routing, last.seed) == \
        (100, 2, 1, "astar-reserve", 5)
    assert sweep.name == "s"


def test_a_sweep_over_several_scenarios(tmp_path, tiny_text, capsys):
    (tmp_path / "tiny.yaml").write_text(tiny_text())
    (tmp_path / "other.yaml").write_text(tiny_text().replace("name: tiny", "name: other"))
    (tmp_path / "s.yaml").write_text("scenario: [tiny.yaml, other.yaml]\nseeds: [1, 2]\n")
    assert [(p.scenario, p.seed) for p in load_sweep(tmp_path / "s.yaml").points] == [
        ("tiny", 1), ("tiny", 2), ("other", 1), ("other", 2)]
    (tmp_path / "s.yaml").write_text("scenario: [tiny.yaml, tiny.yaml]\n")
    assert "line 1: key scenario: tiny.yaml and tiny.yaml are both named 'tiny'" in bad_input(
        capsys, "sweep", tmp_path / "s.yaml")


def test_ids_are_stable_and_follow_the_resolved_scenario(tmp_path, tiny_text):
    (tmp_path / "tiny.yaml").write_text(tiny_text())
    (tmp_path / "s.yaml").write_text("scenario: tiny.yaml\nparameters:\n  robots.count: [1, 2]\n")
    first = [p.id for p in load_sweep(tmp_path / "s.yaml").points]
    assert [p.id for p in load_sweep(tmp_path / "s.yaml").points] == first
    assert first[0].startswith("tiny-astar-emptiest-seed3-robots.count=1-")
    changed = [p.id for p in load_sweep(tmp_path / "s.yaml", ["robots.speed=2"]).points]
    assert not set(changed) & set(first), "another scenario must not reuse (resume) the old points"


@settings(deadline=None)
@given(st.integers(-50, 50), st.integers(0, 60), st.integers(1, 9))
def test_integer_ranges_include_stop_when_a_step_lands_on_it(start, span, step):
    values = range_values(start, start + span, step)
    assert values == list(range(start, start + span + 1, step))


@settings(deadline=None)
@given(st.floats(-100, 100), st.floats(0, 100), st.floats(0.1, 10))
def test_float_ranges_stay_within_bounds(start, span, step):
    values = range_values(start, start + span, step)
    assert values[0] == pytest.approx(start) and len(values) == math.floor(span / step + 1e-9) + 1
    assert all(b - a == pytest.approx(step, abs=1e-9) for a, b in zip(values, values[1:]))
    assert values[-1] <= start + span + 1e-6


@settings(deadline=None)
@given(st.one_of(st.integers(), st.floats(allow_nan=False), st.booleans(), st.text(max_size=20),
                 st.lists(st.integers(), max_size=3)))
def test_override_values_read_back_exactly(value):
    assert yaml.safe_load(yaml_value(value)) == value


BAD_SWEEPS = {
    "unknown top-level key": ("paramters:\n  robots.count: [1]\n", "line 2: key paramters: unknown key"),
    "unknown scenario key": ("parameters:\n  robots.cont: [1, 2]\n", "line 3: key parameters.robots.cont"),
    "bad value": ("parameters:\n  robots.count: [1, -2]\n", "key parameters.robots.count (value -2)"),
    "half a range": ("parameters:\n  robots.count: {start: 1, stop: 5}\n", "key parameters.robots.count: a range"),
    "not a list": ("parameters:\n  robots.count: 5\n", "key parameters.robots.count: give a list"),
    "repeated value": ("parameters:\n  robots.count: [2, 2]\n", "value 2 is listed twice"),
    "unknown routing": ("policies:\n  routing: [astar, astr]\n", "line 3: key policies.routing: unknown routing"),
    "a list as a routing name": ("policies:\n  routing: [[]]\n", "key policies.routing: policies are named by text"),
    "seed as a parameter": ("parameters:\n  seed: [1, 2]\n", "vary seed with the sweep's key seeds"),
    "fractional seed": ("seeds: [1, 1.5]\n", "key seeds: seeds are integers"),
    "point out of range": ("parameters:\n  warmup_s: [0, 900]\n", "key parameters.warmup_s (value 900)"),
    "target of an unknown KPI": ("target: {kpi: on_time, at_least: 0.95}\n", "key target.kpi: unknown KPI"),
    "target with two bounds": ("target: {kpi: on_time_rate, at_least: 0.9, at_most: 1}\n",
                               "key target: give exactly one of at_least or at_most"),
    "target without a bound": ("target: {kpi: on_time_rate}\n", "key target: give exactly one of"),
}


@pytest.mark.parametrize("scenario", ["[]", "''"])
def test_a_sweep_of_no_scenario_exits_2(tmp_path, capsys, scenario):  # it had no points, then no results: exit 1
    (tmp_path / "s.yaml").write_text(f"name: none\nscenario: {scenario}\n")
    err = bad_input(capsys, "sweep", tmp_path / "s.yaml", "--out", tmp_path / "out")
    assert "line 2: key scenario: give a scenario file, or a list of at least one" in err


@pytest.mark.parametrize("body, message", BAD_SWEEPS.values(), ids=list(BAD_SWEEPS))
def test_bad_sweep_files_exit_2_naming_the_key(tmp_path, tiny_scenario, capsys, body, message):
    (tmp_path / "s.yaml").write_text("scenario: tiny.yaml\n" + body)
    err = bad_input(capsys, "sweep", tmp_path / "s.yaml", "--out", tmp_path / "out")
    assert message in err and str(tmp_path / "s.yaml") in err
    assert not (tmp_path / "out" / "results.parquet").exists()


def test_bad_command_lines_exit_2(tmp_path, tiny_scenario, capsys):
    (tmp_path / "s.yaml").write_text("scenario: tiny.yaml\nparameters:\n  robots.count: [1, 2]\n")
    assert "varies this key (parameters.robots.count)" in bad_input(capsys, "sweep", tmp_path / "s.yaml",
                                                                    "--set", "robots.count=3")
    assert "key scenario: " in bad_input(capsys, "sweep", _write(tmp_path / "m.yaml", "scenario: nope.yaml\n"))
    assert "--workers 0" in bad_input(capsys, "sweep", tmp_path / "s.yaml", "--workers", "0")
    assert "cannot read the sweep" in bad_input(capsys, "sweep", tmp_path / "absent.yaml")


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_results_are_long_format_over_complete_run_folders(local_run):
    out, df = local_run
    sweep = short_sweep()
    assert len(df) == len(sweep.points) == 24
    assert list(df.columns[:6]) == ["id", "scenario", "routing", "slotting", "seed", "robots.count"]
    assert list(df["id"]) == [p.id for p in sweep.points], "rows in grid order"
    for p, row in zip(sweep.points, df.to_dict("records")):
        folder = point_folder(out, p)
        assert all((folder / name).is_file() for name in POINT_FILES)
        kpis = json.loads((folder / "kpis.json").read_text())
        assert set(kpis) <= set(df.columns)
        assert (row["robots.count"], row["routing"], row["seed"]) == (p.parameters["robots.count"], p.routing, p.seed)
        assert row["robots"] == p.parameters["robots.count"] and row["sim_time_s"] == 20
        assert all(row[k] == v or (v is None and math.isnan(row[k])) for k, v in kpis.items())
    assert (out / "report.html").is_file() and not list((out / "points").glob(".staging-*"))


def test_ray_gives_the_same_kpis_as_local_processes(local_run, tmp_path, capsys):
    pytest.importorskip("ray")
    code, stdout, _ = run_cli(capsys, "sweep", QUICK, "--executor", "ray", "--workers", "2", "--out", tmp_path, *SHORT)
    assert code == 0 and "24 run on ray" in stdout
    pd.testing.assert_frame_equal(results(tmp_path).drop(columns=WALL), local_run[1].drop(columns=WALL))


def test_interrupted_sweep_resumes_without_redoing_finished_points(local_run, tmp_path, capsys):
    sweep = short_sweep()
    for _ in zip(range(5), execute(sweep, tmp_path, workers=1, progress=False)):
        pass  # the generator is closed after 5 points: an interruption
    assert len(results(tmp_path)) == 5, "results.parquet holds the finished points"
    finished = [point_folder(tmp_path, p) for p in sweep.points[:5]]
    assert [f.is_dir() for f in finished] == [True] * 5 and not point_folder(tmp_path, sweep.points[5]).exists()
    (finished[4] / "kpis.json").unlink()  # a half-written point: it must be run again
    (finished[3] / "point.json").write_text("{")  # and a damaged one
    (tmp_path / "points" / ".staging-leftover").mkdir()
    (tmp_path / "points" / ".staging-leftover" / "lock").write_text("pid 1\n")  # its worker is gone: lock free
    stamps = {f: (f / "events.parquet").stat().st_mtime_ns for f in finished[:3]}

    code, stdout, _ = run_cli(capsys, "sweep", QUICK, "--out", tmp_path, *SHORT)
    assert code == 0 and "24 points (3 already done, 21 run on local)" in stdout
    assert {f: (f / "events.parquet").stat().st_mtime_ns for f in finished[:3]} == stamps, "not redone"
    assert (finished[4] / "kpis.json").is_file() and json.loads((finished[3] / "point.json").read_text())
    assert not (tmp_path / "points" / ".staging-leftover").exists()
    pd.testing.assert_frame_equal(results(tmp_path).drop(columns=WALL), local_run[1].drop(columns=WALL))

    code, stdout, _ = run_cli(capsys, "sweep", QUICK, "--out", tmp_path, *SHORT)
    assert code == 0 and "(24 already done, 0 run" in stdout


def test_duckdb_reads_the_results(local_run):
    duckdb = pytest.importorskip("duckdb")
    out, df = local_run
    query = (f"SELECT routing, \"robots.count\", avg(throughput_per_hour) AS throughput FROM "
             f"'{out / 'results.parquet'}' GROUP BY ALL ORDER BY routing, \"robots.count\"")
    got = duckdb.sql(query).df()
    want = df.groupby(["routing", "robots.count"], as_index=False)["throughput_per_hour"].mean()
    assert got["throughput"].tolist() == pytest.approx(want["throughput_per_hour"].tolist())


def test_a_sweep_with_a_target_prints_its_sizing(tmp_path, tiny_text, capsys):
    (tmp_path / "tiny.yaml").write_text(tiny_text())
    (tmp_path / "s.yaml").write_text("scenario: tiny.yaml\nparameters:\n  robots.count: [1, 2]\nduration_s: 300\n"
                                     "target: {kpi: robots, at_least: 2}\n")
    assert main(["sweep", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "\nbottom line: The highest mean `throughput_per_hour`" in out
    assert "the smallest point that keeps `robots` at or above 2 is robots.count=2: 2." in out
