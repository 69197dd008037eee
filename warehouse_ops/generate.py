"""Parametric rack-and-aisle warehouses in the project's layout text.

For example ``rack_rows=2, rack_blocks=2, rack_length=4, station_cells=1,
front_width=4, homes=2`` (outbound on the left, inbound on the right)::

    ###################
    #.................#
    #P.H.RRRR.RRRR....#
    #....RRRR.RRRR....#
    #................D#
    #P...RRRR.RRRR....#
    #..H.RRRR.RRRR....#
    #.................#
    ###################

Precisely:

* An outer wall of ``#`` all round.
* The rack area: ``rack_rows`` rows of racks, top to bottom. A rack row is
  ``rack_blocks`` blocks of ``rack_length`` ``R`` cells along x, each block
  ``rack_depth`` cells deep (2 = back-to-back racks: every cell still faces an
  aisle, so every cell is a slot). ``aisle_width`` free rows lie between
  consecutive rack rows and ``cross_aisle_width`` free columns between
  consecutive blocks. The rack area is therefore
  ``rack_blocks * rack_length + (rack_blocks - 1) * cross_aisle_width`` wide
  and ``rack_rows * rack_depth + (rack_rows - 1) * aisle_width`` high.
* Between the rack area and the wall: ``front_width`` free cells on
  ``station_side`` and on ``dock_side`` (the front areas, where robots queue
  and park), ``border_width`` on the other sides. The grid is
  ``2 + left + rack width + right`` wide, likewise high (:func:`layout_size`).
* Stations stand in the first free row/column next to their wall, leaving the
  corner cell at each end free: ``outbound_stations`` outbound stations
  (``P``) on ``station_side``, ``inbound_stations`` docks (``D``) on
  ``dock_side``, each ``station_cells`` adjacent cells along the wall, evenly
  spaced with at least one free cell between neighbouring stations. On a
  shared wall the two kinds are interleaved (P D P for 2 + 1).
* ``chargers`` > 0: charger cells (``C``) along the ``dock_side`` wall, in
  the first free row/column as the docks, evenly spaced over the wall's cells
  that are no dock and no neighbour of one (this needs ``front_width >= 2``).
* ``homes`` > 0: ``H`` cells in the outbound front area, in rows 2, 4, ...
  cells in from the wall (never the row next to the stations, nor the row
  next to the racks) and on every other cell along the stretch of wall that
  faces the racks, so parked robots never block a station, an aisle or a
  slot's access cell; the homes are spread evenly over these candidates.
  This needs ``front_width >= 4``.

With the other fields at their defaults, ``rack_rows=20, rack_blocks=10,
front_width=25`` gives 161 x 63 cells, the geometry of the MovingAI map
warehouse-10-20-10-2-1, and ``rack_rows=40, rack_blocks=20, front_width=50``
gives 321 x 123, that of warehouse-20-40-10-2-1.

Everything is deterministic. Parameters that cannot make a valid layout
raise :class:`~warehouse_ops.errors.InputError` naming the ``layout.generate``
key to change (prefixed by ``where(key)``: the scenario file and line). The
grid's size is checked against the ``grid_cells`` limit when the scenario is
validated, before anything is drawn.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable

from .errors import InputError

if TYPE_CHECKING:  # the type only: sections validates a config with layout_size
    from .sections import GenerateConfig

Where = Callable[[str], str]

KEY = "layout.generate"
SIDES = ("left", "right", "top", "bottom")
Cell = tuple[int, int]


def _rack_area(c: GenerateConfig) -> tuple[int, int]:
    """(width, height) of the rack area."""
    return (c.rack_blocks * c.rack_length + (c.rack_blocks - 1) * c.cross_aisle_width,
            c.rack_rows * c.rack_depth + (c.rack_rows - 1) * c.aisle_width)


def _margins(c: GenerateConfig) -> dict[str, int]:
    """Free cells between the rack area and the wall, per side."""
    fronts = (c.station_side, c.dock_side)
    return {s: c.front_width if s in fronts else c.border_width for s in SIDES}


def layout_size(config: GenerateConfig) -> tuple[int, int]:
    """(width, height) of the generated grid, walls included."""
    rw, rh = _rack_area(config)
    m = _margins(config)
    return 2 + m["left"] + rw + m["right"], 2 + m["top"] + rh + m["bottom"]


def _cell(side: str, depth: int, along: int, width: int, height: int) -> Cell:
    """The cell *depth* cells in from the *side* wall, at position *along* on it."""
    if side == "left":
        return 1 + depth, along
    if side == "right":
        return width - 2 - depth, along
    if side == "top":
        return along, 1 + depth
    return along, height - 2 - depth


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _wall_stations(c: GenerateConfig, side: str, length: int, where: Where) -> list[tuple[str, int]]:
    """(character, first position along the wall) of each station on one wall."""
    counts = {"P": c.outbound_stations if side == c.station_side else 0,
              "D": c.inbound_stations if side == c.dock_side else 0}
    k, cells = sum(counts.values()), c.station_cells
    span = length - 4  # positions 2 .. length - 3: the wall without its corner cells
    spare = span - k * cells - (k - 1)
    if k and spare < 0:  # checked before listing the stations: there may be billions
        what = " and ".join(_plural(n, name) for n, name in
                            ((counts["P"], "outbound station"), (counts["D"], "inbound dock")) if n)
        key = "outbound_stations" if counts["P"] else "inbound_stations"
        raise InputError(f"{where(f'{KEY}.{key}')}: {what} of {_plural(cells, 'cell')} each do not fit "
                         f"along the {side} wall (room for {span} cells, they need "
                         f"{k * cells + k - 1} with a free cell between stations); use fewer "
                         f"stations or a longer wall")
    order = sorted(((i + 0.5) / n, ch != "P", ch) for ch, n in counts.items() for i in range(n))
    return [(ch, 2 + i * (cells + 1) + spare * (i + 1) // (k + 1))
            for i, (_, _, ch) in enumerate(order)]


def _home_cells(c: GenerateConfig, width: int, height: int, where: Where) -> list[Cell]:
    """The ``homes`` cells, spread evenly over the candidates in the outbound front area."""
    if c.homes == 0:
        return []
    side = c.station_side
    rw, rh = _rack_area(c)
    m = _margins(c)
    lo, span = (1 + m["top"], rh) if side in ("left", "right") else (1 + m["left"], rw)
    room = [_cell(side, d, a, width, height)
            for a in range(lo, lo + span, 2) for d in range(2, c.front_width - 1, 2)]
    if c.homes > len(room):
        raise InputError(f"{where(f'{KEY}.homes')}: {c.homes} homes do not fit in the front area "
                         f"(room for {len(room)}: every other cell along the {side} wall, "
                         f"2, 4, ... cells in, up to front_width - 2 = {c.front_width - 2}; "
                         f"homes need front_width >= 4)")
    return [room[(2 * i + 1) * len(room) // (2 * c.homes)] for i in range(c.homes)]


def _charger_cells(c: GenerateConfig, width: int, height: int, grid: list[list[str]], where: Where) -> list[Cell]:
    """The ``chargers`` cells along the dock-side wall: evenly spread over its cells clear of the stations."""
    if c.chargers == 0:
        return []
    side = c.dock_side
    if c.front_width < 2:
        raise InputError(f"{where(f'{KEY}.chargers')}: chargers stand along the {side} wall and need "
                         f"front_width >= 2 (it is {c.front_width})")
    length = height if side in ("left", "right") else width
    cells = [_cell(side, 0, a, width, height) for a in range(1, length - 1)]
    taken = {i for i, (x, y) in enumerate(cells) if grid[y][x] != "."}
    room = [cell for i, cell in enumerate(cells) if not taken & {i - 1, i, i + 1}]
    if c.chargers > len(room):
        raise InputError(f"{where(f'{KEY}.chargers')}: {c.chargers} chargers do not fit along the {side} wall "
                         f"(room for {len(room)} cells clear of the stations)")
    return [room[(2 * i + 1) * len(room) // (2 * c.chargers)] for i in range(c.chargers)]


def _check(c: GenerateConfig, where: Where) -> None:
    """Reject parameters that give no valid layout before drawing it."""
    if c.outbound_stations == 0 and c.inbound_stations == 0:
        raise InputError(f"{where(f'{KEY}.outbound_stations')}: a layout needs a station, but "
                         f"outbound_stations and inbound_stations are both 0")
    for side, n in ((c.station_side, c.outbound_stations), (c.dock_side, c.inbound_stations)):
        if n and side in ("top", "bottom") and c.front_width < 2:
            raise InputError(f"{where(f'{KEY}.front_width')}: 1 puts the {side} stations on the access "
                             f"cells of the first rack row; use front_width >= 2")


def generate_layout_text(config: GenerateConfig, where: Where = str) -> str:
    """A rack-and-aisle warehouse in the project's layout text; *where(key)* prefixes messages about a key."""
    c = config
    _check(c, where)
    width, height = layout_size(c)
    m = _margins(c)
    grid = [["#"] * width] + [["#"] + ["."] * (width - 2) + ["#"] for _ in range(height - 2)]
    grid.append(["#"] * width)
    for row in range(c.rack_rows):
        top = 1 + m["top"] + row * (c.rack_depth + c.aisle_width)
        for block in range(c.rack_blocks):
            left = 1 + m["left"] + block * (c.rack_length + c.cross_aisle_width)
            for y in range(top, top + c.rack_depth):
                grid[y][left:left + c.rack_length] = ["R"] * c.rack_length
    for side in dict.fromkeys((c.station_side, c.dock_side)):
        length = height if side in ("left", "right") else width
        for ch, start in _wall_stations(c, side, length, where):
            for along in range(start, start + c.station_cells):
                x, y = _cell(side, 0, along, width, height)
                grid[y][x] = ch
    for x, y in _home_cells(c, width, height, where):
        grid[y][x] = "H"
    for x, y in _charger_cells(c, width, height, grid, where):
        grid[y][x] = "C"
    return "\n".join("".join(row) for row in grid) + "\n"
