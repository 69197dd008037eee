"""compare: common random numbers, the paired statistics they buy, the CLI's files and its bad input."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import bad_input, run_cli

from warehouse_ops.compare import (
    Combination,
    combinations,
    replication_seeds,
    run_comparison,
    variant,
)
from warehouse_ops.kpi_catalogue import headline
from warehouse_ops.report.bottom_line import bottom_line
from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import build_layout, simulate
from warehouse_ops.summary import COLUMNS, ID_COLUMNS


def test_replication_seeds_are_pinned_and_stable_as_replications_grow():
    assert replication_seeds(7, 3) == [1201125462, 3618983171, 3831650445]
    assert replication_seeds(7, 6)[:3] == replication_seeds(7, 3)
    assert len(set(replication_seeds(7, 50))) == 50
    assert replication_seeds(8, 3) != replication_seeds(7, 3)


def test_labels_name_only_what_varies():
    assert [c.label for c in combinations(["astar", "astar-reserve"], ["abc"])] == ["astar", "astar-reserve"]
    assert [c.label for c in combinations(["astar"], ["abc", "random"])] == ["abc", "random"]
    assert combinations(["a", "b"], ["x", "y"])[1] == Combination("a", "y", "a + y")
    assert [c.label for c in combinations(["a"], ["x"], ["k=1", "k=2"])] == ["k=1", "k=2"]
    assert combinations(["a", "b"], ["x"], ["k=1", "k=2"])[3] == Combination("b", "x", "b + k=2", "k=2")


def _rows(events, name, columns):
    rows = events[events["event"] == name][columns]
    return rows.astype(str).reset_index(drop=True)


def test_common_random_numbers_same_orders_people_and_stock_across_policies(tiny_scenario):
    scenario = load_scenario(tiny_scenario)
    layout = build_layout(scenario)
    seeds = replication_seeds(scenario.seed, 2)
    runs = {}
    for combo in (Combination("astar", "emptiest", "a"), Combination("astar-reserve", "random", "b")):
        for i, seed in enumerate(seeds):
            runs[combo.label, i] = simulate(variant(scenario, combo, seed), progress=False, layout=layout).events()
    for i in range(2):
        a, b = runs["a", i], runs["b", i]
        for name, cols in (("order_arrived", ["t", "order", "kind", "qty"]), ("stock", ["slot", "sku", "qty"]),
                           ("spawn", ["agent", "x", "y"])):
            assert _rows(a, name, cols).equals(_rows(b, name, cols)), (name, i)
        assert not _rows(a, "move", ["t", "agent", "x", "y"]).equals(_rows(b, "move", ["t", "agent", "x", "y"]))
    orders = ["t", "order", "kind", "qty"]
    assert not _rows(runs["a", 0], "order_arrived", orders).equals(_rows(runs["a", 1], "order_arrived", orders))


def test_paired_interval_is_narrower_than_the_unpaired_one(tiny_scenario):
    scenario = load_scenario(tiny_scenario)
    result = run_comparison(scenario, build_layout(scenario), ["astar", "astar-reserve"], ["emptiest"], 4,
                            workers=1, progress=False)
    s = result.summary.set_index(["kpi", "policy"])
    for kpi in ("cycle_time_mean_s", "throughput_per_hour", "travel_cells", "robot_utilization"):
        row = s.loc[(kpi, "astar-reserve")]
        assert row["diff_half_width"] < row["unpaired_half_width"], kpi
    # under CRN both policies see the same arrivals: the paired difference is exactly 0
    arrived = s.loc[("orders_arrived", "astar-reserve")]
    assert arrived["diff"] == 0 and arrived["diff_half_width"] == 0 and arrived["unpaired_half_width"] > 0
    assert arrived["verdict"] == "no difference" and not arrived["too_wide"]


def test_three_policies_get_bonferroni_intervals(tiny_scenario):
    scenario = load_scenario(tiny_scenario, ["duration_s=120"])
    result = run_comparison(scenario, build_layout(scenario), ["astar"], ["emptiest", "random", "closest-open"], 3,
                            workers=1, progress=False)
    s = result.summary
    assert s["diff_confidence"].tolist() == pytest.approx([1 - 0.05 / 2] * len(s))
    assert len(result.kpis) == 9 and list(result.kpis["policy"].unique()) == ["emptiest", "random", "closest-open"]
    k = result.kpis.set_index(["policy", "replication"])["travel_cells"]
    d = k["random"].to_numpy() - k["emptiest"].to_numpy()
    row = s[(s["kpi"] == "travel_cells") & (s["policy"] == "random")].iloc[0]
    from scipy.stats import t
    assert row["diff_half_width"] == pytest.approx(t.ppf(1 - 0.025 / 2, 2) * d.std(ddof=1) / np.sqrt(3))


def test_compare_cli_writes_kpis_summary_and_report(tiny_scenario, tmp_path, capsys):
    out = tmp_path / "cmp"
    code, stdout, stderr = run_cli(capsys, "compare", tiny_scenario, "--routing", "astar,astar-reserve",
                                   "--replications", 2, "--out", out, "--set", "duration_s=200")
    assert code == 0, stderr
    assert stdout.strip().splitlines()[-1] == str(out / "report.html")
    kpis = pd.read_csv(out / "kpis.csv")
    assert list(kpis.columns[:5]) == list(ID_COLUMNS)
    assert kpis[["policy", "replication"]].values.tolist() == [["astar", 1], ["astar", 2],
                                                               ["astar-reserve", 1], ["astar-reserve", 2]]
    assert kpis["seed"].tolist() == replication_seeds(3, 2) * 2
    assert {"throughput_per_hour", "cycle_time_mean_s", "wall_time_s", "events"} <= set(kpis.columns)
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.columns) == list(COLUMNS)
    assert len(summary) == 2 * (len(kpis.columns) - len(ID_COLUMNS))
    assert set(summary.loc[summary["policy"] == "astar", "verdict"]) == {"baseline"}
    assert f"bottom line: {bottom_line(summary).text}" in stdout.splitlines()  # the report's sentence, as printed
    for kpi in ("throughput_per_hour", "cycle_time_mean_s"):
        row = summary[(summary["kpi"] == kpi) & (summary["policy"] == "astar-reserve")].iloc[0]
        values = kpis[kpi].to_numpy().reshape(2, 2)
        assert row["diff"] == pytest.approx((values[1] - values[0]).mean())
        assert row["mean"] == pytest.approx(values[1].mean())
    html = (out / "report.html").read_text()
    assert html.count("* plotly.js v") == 1
    assert "Verdict" in html and "Replay" in html and "Plotly.addFrames" in html
    meta = json.loads((out / "compare.json").read_text())
    assert meta["seeds"] == replication_seeds(3, 2) and meta["baseline"] == "astar"


def test_a_row_of_kpis_csv_is_reproduced_by_run_with_its_seed(tiny_scenario, tmp_path, capsys):
    out = tmp_path / "cmp"
    assert run_cli(capsys, "compare", tiny_scenario, "--routing", "astar,astar-reserve", "--replications", 2,
                   "--out", out, "--set", "duration_s=150")[0] == 0
    row = pd.read_csv(out / "kpis.csv").iloc[3]
    code, _, err = run_cli(capsys, "run", tiny_scenario, "--routing", row["routing"], "--seed", row["seed"],
                           "--set", "duration_s=150", "--out", tmp_path / "run", "--no-report")
    assert code == 0, err
    kpis = json.loads((tmp_path / "run" / "kpis.json").read_text())
    for key in ("orders_arrived", "orders_completed", "travel_cells", "events", "cycle_time_mean_s", "wait_s"):
        assert kpis[key] == pytest.approx(row[key]), key


@pytest.mark.parametrize("argv, message", [
    (["--routing", "astar,teleport"], "--routing: unknown routing policy 'teleport'"),
    (["--routing", "astar,"], "an empty policy name"),
    (["--routing", "astar,astar"], "astar given more than once"),
    (["--routing", ",".join(["astar"] * 3000)], "given more than once"),  # the message stays one short line
    (["--routing", "x" * 100_000], "unknown routing policy 'xxxx"),
    (["--routing", "astar", "--slotting", "emptiest,nope"], "--slotting: unknown slotting policy 'nope'"),
    (["--routing", "astar", "--replications", "1"], "--replications: at least 2"),
    (["--routing", "astar", "--executor", "dask"], "invalid choice: 'dask'"),
    (["--routing", "astar", "--set", "robots.count=-1"], "robots.count"),
    (["--routing", "astar", "--set", "robots.legs=2"], "unknown key"),
    (["--routing", "astar", "--vary", "robots.count"], "--vary 'robots.count': give KEY=V1,V2,..."),
    (["--routing", "astar", "--vary", "robots.count=2"], "give at least two values"),
    (["--routing", "astar", "--vary", "robots.count=2,2"], "2 given more than once"),
    (["--routing", "astar", "--vary", "robots.count=2,-1"], "robots.count"),
    (["--routing", "astar", "--vary", "robots.legs=1,2"], "unknown key"),
    ([], "the following arguments are required: --routing"),
])
def test_bad_input_exits_2_and_leaves_earlier_outputs(tiny_scenario, tmp_path, capsys, argv, message):
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "kpis.csv").write_text("earlier\n")
    err = bad_input(capsys, "compare", tiny_scenario, *argv, "--out", out)
    assert message in err and len(err) < 500, err[:500]
    assert (out / "kpis.csv").read_text() == "earlier\n"
    assert sorted(p.name for p in out.iterdir()) == ["kpis.csv"]


def test_a_variant_must_keep_the_floor(capsys):
    small = Path(__file__).resolve().parents[1] / "scenarios" / "small.yaml"
    err = bad_input(capsys, "compare", small, "--routing", "astar", "--vary", "layout.generate.front_width=10,12")
    assert "--vary 'layout.generate.front_width=10'" in err and "changes the floor" in err and "sweep" in err


def test_bad_scenario_and_policy_folders_exit_2(tiny_scenario, tmp_path, capsys):
    assert "cannot read" in bad_input(capsys, "compare", tmp_path / "missing.yaml", "--routing", "astar")
    empty = tmp_path / "empty"
    empty.mkdir()
    assert "no policy.json" in bad_input(capsys, "compare", tiny_scenario, "--routing", "astar", "--policy", empty)
    (empty / "policy.json").write_text('{"decision": "routing", "policy": "dqn"}')
    err = bad_input(capsys, "compare", tiny_scenario, "--routing", "astar", "--policy", empty)
    assert "policy 'dqn' is not among --routing or --slotting" in err


def test_replications_in_parallel_equal_those_in_process(tiny_scenario):
    scenario = load_scenario(tiny_scenario, ["duration_s=120"])
    layout = build_layout(scenario)
    args = (scenario, layout, ["astar", "astar-reserve"], ["emptiest"], 2)
    one = run_comparison(*args, workers=1, progress=False).kpis.drop(columns="wall_time_s")
    two = run_comparison(*args, workers=2, progress=False).kpis.drop(columns="wall_time_s")
    pd.testing.assert_frame_equal(one, two)
    assert np.isfinite(one["cycle_time_mean_s"]).all()
    assert set(headline()) - {"wall_time_s"} <= set(one.columns)


def test_variants_of_the_scenario_are_compared_with_common_random_numbers(tiny_scenario, tmp_path, capsys):
    out = tmp_path / "cmp"
    code, stdout, stderr = run_cli(capsys, "compare", tiny_scenario, "--routing", "astar", "--replications", 2,
                                   "--vary", "robots.count=1,2", "--out", out, "--set", "duration_s=200")
    assert code == 0, stderr
    kpis = pd.read_csv(out / "kpis.csv")
    assert kpis[["policy", "variant", "robots"]].values.tolist() == [
        ["robots.count=1", "robots.count=1", 1], ["robots.count=1", "robots.count=1", 1],
        ["robots.count=2", "robots.count=2", 2], ["robots.count=2", "robots.count=2", 2]]
    assert kpis["seed"].tolist() == replication_seeds(3, 2) * 2
    assert kpis.groupby("seed")["orders_arrived"].nunique().eq(1).all(), "the same orders in every variant"
    summary = pd.read_csv(out / "summary.csv")
    row = summary[(summary["kpi"] == "robots") & (summary["policy"] == "robots.count=2")].iloc[0]
    assert row["diff"] == 1
    assert json.loads((out / "compare.json").read_text())["variants"] == ["robots.count=1", "robots.count=2"]
    assert "baseline robots.count=1" in stdout
