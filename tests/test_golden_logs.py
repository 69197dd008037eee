"""Golden event logs: each bundled scenario under each routing policy logs exactly what it logged when
``golden/event_logs.json`` was written, row for row (a refactor that changes behaviour shows here).

A log is compared by the SHA-256 of its contract columns written as CSV, with its row count and
event counts beside it to tell where two logs part. The learned policies run from the small
trained folders in ``golden/policies/`` (committed, so no training is part of the comparison).
``GOLDEN_WRITE=1`` rewrites the file from the code as it is: only when a change of behaviour is
intended, and said so in its commit.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pytest
from helpers import bundled_scenarios

from warehouse_ops.scenario import load_scenario
from warehouse_ops.simulation import simulate

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = Path(__file__).resolve().parent / "golden"
LOGS = GOLDEN / "event_logs.json"
COLUMNS = ["t", "event", "agent", "x", "y", "order", "slot", "qty", "sku", "kind", "other", "value"]
LEARNED = {  # routing -> (scenario, its trained folder)
    "qtables": ("paper/multi_agent.yaml", GOLDEN / "policies" / "qtables"),
    "dqn": ("nav_routing.yaml", GOLDEN / "policies" / "dqn"),
}


def cases() -> list[tuple[str, str]]:
    """(scenario path under scenarios/, routing): every bundled scenario under both planners, and the learned
    policies on their own scenarios."""
    names = [p.relative_to(ROOT / "scenarios").as_posix() for p in bundled_scenarios()]
    return [(n, r) for n in names for r in ("astar", "astar-reserve")] + [(s, r) for r, (s, _) in LEARNED.items()]


def fingerprint(scenario: str, routing: str) -> dict:
    """Rows, event counts and the hash of the contract columns of a brief run (300 s; 30 s in lifelong mode)."""
    path = ROOT / "scenarios" / scenario
    base = load_scenario(path)
    brief = 30 if base.orders.mode == "lifelong" else 300
    sets = [f"duration_s={brief}", "warmup_s=0", f"policies.routing={routing}"]
    sc = load_scenario(path, sets)
    dirs = {"routing": str(LEARNED[routing][1])} if routing in LEARNED else None
    df = simulate(sc, policy_dirs=dirs, progress=False).events()[COLUMNS]
    text = df.to_csv(index=False, float_format="%.9g")
    counts = df["event"].astype(str).value_counts()
    return {"rows": len(df), "events": {k: int(counts[k]) for k in sorted(counts.index)},
            "sha256": hashlib.sha256(text.encode()).hexdigest()}


CASES = cases()


@pytest.fixture(scope="module")
def golden() -> dict:
    if os.environ.get("GOLDEN_WRITE"):
        LOGS.write_text(json.dumps({f"{s} {r}": fingerprint(s, r) for s, r in CASES}, indent=1) + "\n")
    return json.loads(LOGS.read_text())


def test_every_case_has_a_golden_log(golden):
    assert sorted(golden) == sorted(f"{s} {r}" for s, r in CASES)


@pytest.mark.parametrize("scenario, routing", CASES, ids=[f"{s}-{r}" for s, r in CASES])
def test_the_log_is_unchanged(golden, scenario, routing):
    assert fingerprint(scenario, routing) == golden[f"{scenario} {routing}"]
