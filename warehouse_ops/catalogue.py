"""Every policy, listed once: one catalogue per decision (routing, slotting, dispatch), read by all the rest.

Scenario validation, the policy cache, ``compare``, the command line's help,
the Makefile's demo lists and the docs take names from here; nothing is
imported until a policy is asked for (:mod:`.registry`). A routing or
slotting policy of another package registers through the entry-point group
``warehouse_ops.routing`` or ``warehouse_ops.slotting``.

``python -m warehouse_ops.catalogue demo routing`` prints the routing
policies ``make demo`` compares (comma-separated); ``names KIND`` prints
every name of a kind.
"""
from __future__ import annotations

import sys

from .registry import Entry, Registry

ROUTING = Registry("routing", [
    Entry("astar", "warehouse_ops.routing.astar:AStarRouter", demo=True),
    Entry("astar-reserve", "warehouse_ops.routing.reserve:ReservationRouter", demo=True),
    Entry("dqn", "warehouse_ops.routing.learned:DqnRouter", demo=True),
    Entry("qtables", "warehouse_ops.routing.qtables:QTablesRouter"),
    Entry("pibt", "warehouse_ops.routing.pibt:PibtRouter"),
], base="warehouse_ops.routing.base:Router", group="warehouse_ops.routing")

SLOTTING = Registry("slotting", [
    Entry("emptiest", "warehouse_ops.slotting.rules:Emptiest", demo=True),
    Entry("closest-open", "warehouse_ops.slotting.rules:ClosestOpen", demo=True),
    Entry("random", "warehouse_ops.slotting.rules:RandomSlot"),
    Entry("abc", "warehouse_ops.slotting.rules:ClassBased"),
    Entry("maxspace-q", "warehouse_ops.slotting.maxspace_q:MaxSpaceQ", demo=True),
], base="warehouse_ops.slotting.base:SlottingPolicy", group="warehouse_ops.slotting")

DISPATCH = Registry("dispatch", [
    Entry("nearest", "warehouse_ops.dispatch:Nearest"),
    Entry("fifo", "warehouse_ops.dispatch:Fifo"),
    Entry("edd", "warehouse_ops.dispatch:Edd"),
], base="warehouse_ops.dispatch:DispatchRule")

CATALOGUES = {r.decision: r for r in (ROUTING, SLOTTING, DISPATCH)}


def check_policy_names(routing: str | None, slotting: str | None = None, source: str | None = None) -> None:
    """Fail early (exit 2) on policy names that do not exist.

    With *source* (the scenario file) the message names it and the key
    ``policies.routing`` / ``policies.slotting``.
    """
    for name, registry in ((routing, ROUTING), (slotting, SLOTTING)):
        if name is not None:
            registry.get(name, f"{source}: key policies.{registry.decision}: " if source else "")


def settings_model(key: str):
    """The settings model of the policy (of any kind) whose settings live under ``policies.<key>``, or None."""
    named = [(r, key) for r in CATALOGUES.values() if key in r]  # the usual case: the key is the policy's name
    others = [(r, n) for r in CATALOGUES.values() for n in r.names() if n != key]
    for registry, name in named + others:
        if registry.settings_key(name) == key:
            return registry.get(name).Settings
    return None


def main(argv: list[str]) -> int:
    """``demo KIND`` or ``names KIND``: print that list of names, comma-separated."""
    if len(argv) != 2 or argv[0] not in ("demo", "names") or argv[1] not in CATALOGUES:
        print(f"usage: python -m warehouse_ops.catalogue {{demo,names}} {{{','.join(CATALOGUES)}}}", file=sys.stderr)
        return 2
    registry = CATALOGUES[argv[1]]
    print(",".join(registry.demo() if argv[0] == "demo" else registry.names()))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
