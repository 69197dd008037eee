"""The sweep report's bottom line: the best point, and the knee in a sentence, computed from the sweep's data."""
import pytest
from test_sweep_report import synthetic

from warehouse_ops.report.bottom_line import Number, plain
from warehouse_ops.report.sweep_bottom_line import knee_sentence, sweep_bottom_line
from warehouse_ops.report.sweep_data import read_results, sweep_report_data
from warehouse_ops.report.sweep_html import write_sweep_report
from warehouse_ops.sweep_run import write_parquet


def test_the_knee_sets_the_gain_past_it_against_the_largest_step_before():
    s = knee_sentence("astar", "throughput_per_hour", [40, 60, 80, 100, 120], [100, 130, 150, 160, 163])
    assert plain(s) == ("For `astar`, throughput stops growing past 100 robots: +1.9% from 100 to 120 against "
                        "+30% from 40 to 60.")
    gains = [p for p in s if isinstance(p, Number)]
    assert [g.value for g in gains] == pytest.approx([100 * (163 / 160 - 1), 30.0])


def test_a_flat_or_still_rising_curve_says_so():
    flat = plain(knee_sentence("a", "throughput_per_hour", [40, 60], [100, 101]))
    assert flat == "For `a`, throughput stops growing past 40 robots: +1.0% from 40 to 60, already flat from the " \
                   "smallest fleet in the grid."
    rising = plain(knee_sentence("a", "throughput_per_hour", [5, 10, 15], [50, 100, 150]))
    assert rising == ("For `a`, throughput still grows at the largest fleet: +50% from 10 to 15 robots; try larger "
                      "fleets.")
    assert knee_sentence("a", "throughput_per_hour", [5, 10], [0, 0]) == []


def test_the_bottom_line_names_the_best_point_and_is_on_the_page(tmp_path):
    df = synthetic({"robots.count": [10, 20, 30]})
    df.loc[df["routing"] == "astar-reserve", "throughput_per_hour"] += 50
    write_parquet(df, {"name": "syn", "parameters": ["robots.count"]}, tmp_path / "r.parquet")
    lines = [plain(s) for s in sweep_bottom_line(sweep_report_data(*read_results(tmp_path / "r.parquet")))]
    assert lines[0] == ("The highest mean `throughput_per_hour` is `astar-reserve`'s 252 orders/h at "
                        "robots.count=20 (95% CI 250 to 254, 3 seeds).")  # tied with 30: the first
    assert lines[1] == ("For `astar`, throughput stops growing past 20 robots: +0.0% from 20 to 30 against "
                        "+98% from 10 to 20.")
    html = write_sweep_report(tmp_path / "r.parquet", tmp_path / "report.html").read_text()
    assert '<p id="bottom-line"' in html and 'data-quantity="gain_10_20"' in html
    assert 'id="kpi-throughput_per_hour"' in html and "neither direction is better" not in html.split("glossary")[0]


def _sized(tmp_path, target: dict):
    df = synthetic({"robots.count": [10, 20, 30], "layout.chargers": [1, 2]})
    df["on_time_rate"] = (df["robots.count"] / 10 * 0.3 + df["layout.chargers"] * 0.05 + df["seed"] * 0.001).clip(
        upper=1.0)  # 10 robots: 0.35 / 0.40; 20: 0.65 / 0.70; 30: 0.95 / 1.0 (+ 0.001 x seed)
    meta = {"name": "syn", "parameters": ["robots.count", "layout.chargers"], "target": target}
    write_parquet(df, meta, tmp_path / "r.parquet")
    return sweep_report_data(*read_results(tmp_path / "r.parquet"))


def test_the_sizing_sentence_names_the_smallest_point_meeting_the_target(tmp_path):
    data = _sized(tmp_path, {"kpi": "on_time_rate", "at_least": 0.95, "at_most": None})
    assert "on_time_rate" in data.table_kpis
    row = data.sizing.set_index("series").loc["astar"]
    assert (row["robots.count"], row["layout.chargers"], bool(row["met"])) == (30, 1, True)
    line = [plain(s) for s in sweep_bottom_line(data) if "smallest point" in plain(s)][0]
    assert line.startswith("For `astar`, the smallest point that keeps `on_time_rate` at or above 0.95 is "
                           "robots.count=30, layout.chargers=1: 0.952 (95% CI 0.95 to 0.954, 3 seeds); its interval crosses "
                           "the target, so more seeds would tell.")
    sure = _sized(tmp_path, {"kpi": "on_time_rate", "at_least": 0.9, "at_most": None})
    assert [plain(s) for s in sweep_bottom_line(sure)][1].endswith("0.952 (95% CI 0.95 to 0.954, 3 seeds).")


def test_a_target_no_point_meets_names_the_best_point(tmp_path):
    data = _sized(tmp_path, {"kpi": "on_time_rate", "at_least": 1.5, "at_most": None})
    assert not data.sizing["met"].any()
    line = [plain(s) for s in sweep_bottom_line(data) if "no point" in plain(s)][0]
    assert line.startswith("For `astar`, no point in the grid keeps `on_time_rate` at or above 1.5; the best is 1")
    assert line.endswith("at robots.count=30, layout.chargers=2: try a larger grid.")
    low = _sized(tmp_path, {"kpi": "on_time_rate", "at_least": None, "at_most": 0.5})
    assert low.sizing.set_index("series").loc["astar", "robots.count"] == 10
