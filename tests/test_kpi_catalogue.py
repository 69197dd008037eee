"""The KPI catalogue: every KPI written anywhere has an entry and every entry is written; adding a KPI is one entry,
which then shows in kpis.json, summary.csv (with a verdict), the run, compare and sweep reports and the docs table."""
import json

import pandas as pd
import pytest
from helpers import CONTRACT_KPIS, run_cli

from warehouse_ops import kpi_catalogue
from warehouse_ops.kpi_catalogue import CATALOGUE, DIRECTIONS, KPI, VIEWS, headline, markdown_table, shown_in
from warehouse_ops.summary import ID_COLUMNS

VERDICTS = {"better", "worse", "no difference", "too few replications"}


@pytest.fixture(scope="module")
def compared(tmp_path_factory, tiny_text):
    """A tiny compare of two routers, 2 replications: its folder."""
    folder = tmp_path_factory.mktemp("compared")
    (folder / "tiny.yaml").write_text(tiny_text())
    from warehouse_ops.cli import main
    assert main(["compare", str(folder / "tiny.yaml"), "--routing", "astar,astar-reserve", "--replications", "2",
                 "--out", str(folder / "cmp"), "--set", "duration_s=120"]) == 0
    return folder / "cmp"


def test_every_written_kpi_has_an_entry_and_every_entry_is_written(compared):
    kpis = pd.read_csv(compared / "kpis.csv")
    assert list(kpis.columns) == list(ID_COLUMNS) + list(CATALOGUE)
    assert set(pd.read_csv(compared / "summary.csv")["kpi"]) == set(CATALOGUE)
    assert set(CONTRACT_KPIS) <= set(CATALOGUE)


def test_every_entry_is_complete():
    for k in CATALOGUE.values():
        assert k.unit and k.meaning.endswith(".") and k.meaning.count(". ") == 0, k.name
        assert k.direction in DIRECTIONS and set(k.views) <= set(VIEWS), k.name
    assert CATALOGUE["wall_time_s"].direction == "none"  # compute time: no better or worse
    assert CATALOGUE["policy_fallbacks"].unit == "trips" and CATALOGUE["policy_fallbacks"].direction == "lower"
    assert shown_in("terminal") == ["throughput_per_hour", "cycle_time_mean_s", "cycle_time_p95_s", "wait_s",
                                    "near_misses"]
    assert headline()[:2] == ["orders_completed", "throughput_per_hour"]
    with pytest.raises(KeyError, match="no KPI view 'banner'"):
        shown_in("banner")


@pytest.mark.parametrize("view", ["bars", "sweep", "sweep_table"])
def test_the_due_time_and_tote_kpis_show_in_the_compare_and_sweep_reports(view):
    assert {"on_time_rate", "travel_per_line"} <= set(shown_in(view))


def test_the_docs_table_has_a_row_per_kpi():
    table = markdown_table().splitlines()
    assert table[0] == "| KPI | unit | meaning | better | headline |" and len(table) == len(CATALOGUE) + 2
    assert "| `throughput_per_hour` | orders/h | Completed orders per hour of the window. | higher | yes |" in table


def moves_per_robot(m) -> float:
    """The toy KPI: robot moves in the window per robot."""
    return m.count("move", robots=True) / max(m.robots, 1)


TOY = KPI("moves_per_robot", "cells", "Cells moved per robot.", "lower", moves_per_robot, headline=True,
          views=tuple(VIEWS))


def test_adding_a_kpi_is_one_catalogue_entry(monkeypatch, tmp_path, tiny_scenario, capsys):
    monkeypatch.setitem(kpi_catalogue.CATALOGUE, TOY.name, TOY)
    code, _, err = run_cli(capsys, "run", tiny_scenario, "--out", tmp_path / "run", "--set", "duration_s=120")
    assert code == 0, err
    kpis = json.loads((tmp_path / "run" / "kpis.json").read_text())
    assert kpis["moves_per_robot"] == pytest.approx(kpis["travel_cells"] / kpis["robots"]) and kpis["travel_cells"]
    page = (tmp_path / "run" / "report.html").read_text()
    assert "moves_per_robot" in page and "Cells moved per robot." in page

    code, out, err = run_cli(capsys, "compare", tiny_scenario, "--routing", "astar,astar-reserve",
                             "--replications", 2, "--out", tmp_path / "cmp", "--set", "duration_s=120")
    assert code == 0, err
    assert "  moves_per_robot (baseline " in out  # the terminal summary
    summary = pd.read_csv(tmp_path / "cmp" / "summary.csv").set_index(["kpi", "policy"])
    row = summary.loc[("moves_per_robot", "astar-reserve")]
    assert row["direction"] == "lower" and row["verdict"] in VERDICTS
    page = (tmp_path / "cmp" / "report.html").read_text()
    assert '<span class="name">moves_per_robot</span>' in page  # a row of the verdict table

    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"name: s\nscenario: {tiny_scenario}\nduration_s: 60\nparameters:\n  robots.count: [1, 2]\n")
    code, _, err = run_cli(capsys, "sweep", sweep, "--out", tmp_path / "sw", "--workers", 1)
    assert code == 0, err
    assert "moves_per_robot" in (tmp_path / "sw" / "report.html").read_text()

    assert "| `moves_per_robot` | cells | Cells moved per robot. | lower | yes |" in markdown_table()


def test_compute_costs_are_shown_apart_and_never_judged(compared):
    assert kpi_catalogue.compute_costs() == ["wall_time_s"] and "wall_time_s" not in headline()
    summary = pd.read_csv(compared / "summary.csv")
    assert set(summary.loc[summary["kpi"] == "wall_time_s", "verdict"]) == {"baseline", "not judged"}
    page = (compared / "report.html").read_text()
    verdicts, cost = page.split('<section id="compute-cost">')
    assert '<span class="name">wall_time_s</span>' not in verdicts and 'href="#kpi-wall_time_s"' in cost
    assert all(f'id="kpi-{name}"' in page for name in CATALOGUE)  # the glossary: one anchor per KPI
    with pytest.raises(ValueError, match="a judged compute cost"):
        kpi_catalogue._catalogue(KPI("cpu_s", "s", "CPU time.", "lower", moves_per_robot, compute_cost=True))
