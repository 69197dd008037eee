"""Grid model of a warehouse: free cells, racks and their slots, stations, homes.

Two text formats are read:

* the project's layout text, one character a cell::

    .  free floor            #  wall or blocked cell
    R  rack cell (blocked) holding one storage slot
    P  outbound pick/pack station cell (free)
    D  inbound dock cell (free)
    H  robot home / parking cell (free)
    w  walkway: free floor that humans keep to (if any ``w`` exists)

* MovingAI ``.map`` files (header ``type``/``height``/``width``/``map``;
  ``.`` and ``G`` free, ``@ O T W`` blocked), whose slots and stations are
  derived by :func:`derive_features`.

A slot is a rack cell with a free 4-neighbour; its access cell is the first
free neighbour in the order north, south, west, east. Adjacent station cells
of one kind form one station whose capacity is its number of cells.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from .errors import InputError, read_input

Cell = tuple[int, int]  # (x, y): x = column, y = row, (0, 0) top-left

LAYOUT_CHARS = {".": "free", "#": "wall", "R": "rack", "P": "outbound", "D": "inbound",
                "H": "home", "w": "walkway"}
MOVINGAI_FREE = set(".G")
MOVINGAI_BLOCKED = set("@OTW")
NEIGHBOURS = ((0, -1), (0, 1), (-1, 0), (1, 0))  # north, south, west, east


@dataclass(frozen=True)
class Slot:
    """A storage slot in a rack cell, used from its access cell."""
    id: str
    rack: Cell
    access: Cell
    capacity: int


@dataclass(frozen=True)
class Station:
    """An inbound dock or outbound pick station: one robot per cell."""
    id: str
    kind: str  # "inbound" | "outbound"
    cells: tuple[Cell, ...]

    @property
    def capacity(self) -> int:
        """Robots served at once: one per cell."""
        return len(self.cells)


@dataclass(frozen=True)
class Layout:
    """A validated warehouse grid; every slot, station and home is reachable."""
    free: np.ndarray  # bool, shape (height, width)
    slots: tuple[Slot, ...]
    stations: tuple[Station, ...]
    homes: tuple[Cell, ...]
    walkways: tuple[Cell, ...]
    source: str = "<layout>"
    chars: tuple[str, ...] = field(default=(), repr=False)

    @property
    def height(self) -> int:
        return self.free.shape[0]

    @property
    def width(self) -> int:
        return self.free.shape[1]

    def is_free(self, cell: Cell) -> bool:
        """True if *cell* is on the grid and passable."""
        x, y = cell
        h, w = self.free.shape  # not the width/height properties: routing asks this on every step
        return 0 <= x < w and 0 <= y < h and bool(self.free[y, x])

    def neighbours(self, cell: Cell) -> list[Cell]:
        """Free 4-neighbours of *cell* in the order N, S, W, E."""
        x, y = cell
        return [(x + dx, y + dy) for dx, dy in NEIGHBOURS if self.is_free((x + dx, y + dy))]

    def stations_of(self, kind: str) -> tuple[Station, ...]:
        """Stations of one kind, in id order."""
        return tuple(s for s in self.stations if s.kind == kind)

    @cached_property
    def free_cells(self) -> tuple[Cell, ...]:
        """Every free cell in row-major order."""
        ys, xs = np.nonzero(self.free)
        return tuple(zip(xs.tolist(), ys.tolist()))

    @cached_property
    def station_cells(self) -> frozenset[Cell]:
        return frozenset(c for s in self.stations for c in s.cells)

    @cached_property
    def access_cells(self) -> frozenset[Cell]:
        return frozenset(s.access for s in self.slots)

    def to_movingai(self) -> str:
        """The grid as a MovingAI map (``.`` free, ``@`` blocked)."""
        rows = ["".join("." if f else "@" for f in row) for row in self.free]
        return f"type octile\nheight {self.height}\nwidth {self.width}\nmap\n" + "\n".join(rows) + "\n"

    def to_text(self) -> str:
        """The grid in the project's layout text."""
        return "\n".join(self.chars) + "\n"


def _lines(text: str, source: str, line_offset: int = 0) -> tuple[list[str], int]:
    """Lines of a grid, checked to be rectangular, and the blank lines dropped at its top.

    Trailing whitespace (``\r`` included) is ignored, and so are blank lines
    before and after the grid; the count of leading ones keeps messages on the
    file's own line numbers.
    """
    rows = [ln.rstrip() for ln in text.split("\n")]
    lead, end = 0, len(rows)
    while lead < end and not rows[lead]:
        lead += 1
    while end > lead and not rows[end - 1]:
        end -= 1
    lines = rows[lead:end]
    if not lines:
        raise InputError(f"{source}: the layout is empty")
    width = len(lines[0])
    top = 1 + line_offset + lead
    for row, ln in enumerate(lines):
        if len(ln) != width:
            raise InputError(f"{source}: layout line {row + top} has {len(ln)} cells, "
                             f"line {top} has {width}: the map must be rectangular")
    return lines, lead


def _where(source: str, x: int, y: int, line_offset: int = 0) -> str:
    return f"{source}: line {y + 1 + line_offset}, column {x + 1} (cell x={x}, y={y})"


def parse_layout_text(text: str, source: str = "<layout>", *, slot_capacity: int = 50,
                      line_offset: int = 0) -> Layout:
    """Read the project's layout text into a validated :class:`Layout`."""
    lines, lead = _lines(text, source, line_offset)
    line_offset += lead
    for y, ln in enumerate(lines):
        for x, ch in enumerate(ln):
            if ch not in LAYOUT_CHARS:
                known = " ".join(repr(c) for c in LAYOUT_CHARS)
                raise InputError(f"{_where(source, x, y, line_offset)}: unknown character "
                                 f"{ch!r} (known: {known})")
    return _build(lines, source, slot_capacity, line_offset)


def parse_movingai_grid(text: str, source: str = "<map>") -> tuple[list[list[str]], int]:
    """A MovingAI map as rows of ``.``/``#``, and the number of header lines."""
    raw = text.replace("\r", "").split("\n")
    header: dict[str, str] = {}
    i = 0
    while i < len(raw) and raw[i].strip().lower() != "map":
        parts = raw[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        elif raw[i].strip():
            raise InputError(f"{source}: line {i + 1}: expected a header line "
                             f"'type|height|width VALUE' or 'map', got {raw[i]!r}")
        i += 1
    if i == len(raw):
        raise InputError(f"{source}: no 'map' line: not a MovingAI map")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise InputError(f"{source}: the header needs integer 'height' and 'width' lines") from None
    if height < 1 or width < 1:
        raise InputError(f"{source}: height and width must be positive")
    first = i + 1
    lines = [ln.rstrip() for ln in raw[first:first + height]]
    if len(lines) < height or any(not ln for ln in lines):
        raise InputError(f"{source}: the header says height {height}, "
                         f"but only {sum(1 for ln in lines if ln)} map rows follow")
    extra = next((n for n in range(first + height, len(raw)) if raw[n].strip()), None)
    if extra is not None:
        raise InputError(f"{source}: line {extra + 1}: more map rows than the header's height {height}")
    grid = []
    for y, ln in enumerate(lines):
        if len(ln) != width:
            raise InputError(f"{source}: line {first + y + 1} has {len(ln)} cells, "
                             f"the header says width {width}")
        row = []
        for x, ch in enumerate(ln):
            if ch in MOVINGAI_FREE:
                row.append(".")
            elif ch in MOVINGAI_BLOCKED:
                row.append("#")
            else:
                raise InputError(f"{_where(source, x, y, first)}: unknown map character {ch!r} "
                                 f"(free: . G; blocked: @ O T W)")
        grid.append(row)
    if not any(c == "." for row in grid for c in row):
        raise InputError(f"{source}: the map has no free cell")
    return grid, first


def parse_movingai(text: str, source: str = "<map>", *, slot_capacity: int = 50,
                   outbound_stations: int = 2, inbound_stations: int = 1) -> Layout:
    """Read a MovingAI ``.map``; slots and stations are derived (see :func:`derive_features`)."""
    grid, first = parse_movingai_grid(text, source)
    chars = derive_features(grid, outbound_stations, inbound_stations)
    return _build(chars, source, slot_capacity, first)


def grid_only(free: np.ndarray, source: str) -> Layout:
    """A bare grid with no slots or stations (for path queries)."""
    chars = tuple("".join("." if f else "#" for f in row) for row in free)
    return Layout(free=free, slots=(), stations=(), homes=(), walkways=(), source=source, chars=chars)


def read_grid(path) -> Layout:
    """Any map file as a bare grid: MovingAI or layout text, not checked for stations."""
    path, text = _read_map(path)
    if _is_movingai(text):
        grid, _ = parse_movingai_grid(text, str(path))
        free = np.array([[c == "." for c in row] for row in grid])
    else:
        lines, lead = _lines(text, str(path))
        for y, ln in enumerate(lines):
            for x, ch in enumerate(ln):
                if ch not in LAYOUT_CHARS:
                    raise InputError(f"{_where(str(path), x, y, lead)}: unknown character {ch!r}")
        free = np.array([[LAYOUT_CHARS[c] not in ("wall", "rack") for c in ln] for ln in lines])
        if not free.any():
            raise InputError(f"{path}: the map has no free cell")
    return grid_only(free, str(path))


def _read_map(path):
    """(path, text) of a map file; an unreadable file is an input error."""
    from pathlib import Path
    return Path(path), read_input(path, "the map")


def _is_movingai(text: str) -> bool:
    first = text.lstrip().split("\n", 1)[0].strip().lower()
    return first.startswith("type") or first.startswith("height")


def derive_features(grid: list[list[str]], outbound: int, inbound: int) -> list[str]:
    """Mark slots and stations on a free/blocked grid.

    Slots: every blocked cell off the map's border with a free 4-neighbour
    becomes a rack cell (``R``). Stations: the free cells of the leftmost
    free column become ``outbound`` candidates and those of the rightmost
    free column ``inbound`` candidates; *outbound* and *inbound* single-cell
    stations are placed evenly spaced along them, never adjacent (fewer if the
    column is too short). Free pockets cut off from
    the largest free region are treated as blocked.
    """
    from .distances import components
    h, w = len(grid), len(grid[0])
    label = components(np.array([[c == "." for c in row] for row in grid]))
    main = np.bincount(label.ravel())[1:].argmax() + 1
    free = label == main
    out = [["." if free[y, x] else "#" for x in range(w)] for y in range(h)]
    for y in range(h):
        for x in range(w):
            if free[y, x] or x in (0, w - 1) or y in (0, h - 1):
                continue
            if any(free[y + dy, x + dx] for dx, dy in NEIGHBOURS):
                out[y][x] = "R"
    cols = np.nonzero(free.any(axis=0))[0]
    for kind, n, col in (("P", outbound, cols[0]), ("D", inbound, cols[-1])):
        ys = np.nonzero(free[:, col])[0]
        if n <= 0:
            continue
        kept = _spaced(ys.tolist(), n)
        for y in kept:
            out[y][col] = kind
    return ["".join(row) for row in out]


def _spaced(cells: list[int], n: int) -> list[int]:
    """Up to *n* evenly spaced entries of *cells*, no two adjacent (they would merge into one station).

    Interior positions first (away from the corners); if they crowd, the whole
    column including its ends; if even that crowds, as many as fit.
    """
    for ends in (False, True):
        pos = np.linspace(0, len(cells) - 1, n if ends else n + 2)
        picks = [cells[i] for i in (pos if ends else pos[1:-1]).round().astype(int)]
        if all(b - a > 1 for a, b in zip(picks, picks[1:])):
            return picks
    kept: list[int] = []
    for y in picks:
        if not kept or y - kept[-1] > 1:
            kept.append(y)
    return kept


def _build(lines: list[str], source: str, slot_capacity: int, line_offset: int) -> Layout:
    """Turn checked character rows into a Layout and validate reachability."""
    h, w = len(lines), len(lines[0])
    free = np.array([[LAYOUT_CHARS[c] not in ("wall", "rack") for c in ln] for ln in lines])
    if not free.any():
        raise InputError(f"{source}: the map has no free cell")
    slots: list[Slot] = []
    homes: list[Cell] = []
    walkways: list[Cell] = []
    station_cells: dict[str, list[Cell]] = {"outbound": [], "inbound": []}
    for y, ln in enumerate(lines):
        for x, ch in enumerate(ln):
            kind = LAYOUT_CHARS[ch]
            if kind == "rack":
                access = next(((x + dx, y + dy) for dx, dy in NEIGHBOURS
                               if 0 <= x + dx < w and 0 <= y + dy < h and free[y + dy, x + dx]), None)
                if access is None:
                    raise InputError(f"{_where(source, x, y, line_offset)}: rack cell 'R' has no "
                                     f"free neighbour, so its slot cannot be used (make it '#')")
                slots.append(Slot(f"slot-{len(slots)}", (x, y), access, slot_capacity))
            elif kind in station_cells:
                station_cells[kind].append((x, y))
            elif kind == "home":
                homes.append((x, y))
            elif kind == "walkway":
                walkways.append((x, y))
    stations = _group_stations(station_cells)
    if not any(s.kind == "outbound" for s in stations) and not any(s.kind == "inbound" for s in stations):
        raise InputError(f"{source}: the layout has no station: mark at least one outbound "
                         f"'P' or inbound 'D' cell")
    layout = Layout(free=free, slots=tuple(slots), stations=stations, homes=tuple(homes),
                    walkways=tuple(walkways), source=source, chars=tuple(lines))
    _check_reachable(layout, line_offset)
    return layout


def _group_stations(cells: dict[str, list[Cell]]) -> tuple[Station, ...]:
    """Group 4-adjacent station cells of one kind into stations."""
    stations = []
    for kind, prefix in (("outbound", "out"), ("inbound", "in")):
        left = set(cells[kind])
        n = 0
        for start in cells[kind]:
            if start not in left:
                continue
            group, todo = [], [start]
            left.discard(start)
            while todo:
                c = todo.pop()
                group.append(c)
                for dx, dy in NEIGHBOURS:
                    nb = (c[0] + dx, c[1] + dy)
                    if nb in left:
                        left.discard(nb)
                        todo.append(nb)
            stations.append(Station(f"{prefix}-{n}", kind, tuple(sorted(group, key=lambda c: (c[1], c[0])))))
            n += 1
    return tuple(stations)


def _check_reachable(layout: Layout, line_offset: int) -> None:
    """Every station, slot access cell and home lies in one connected region."""
    from .distances import components
    label = components(layout.free)
    first = layout.stations[0].cells[0]
    region = label[first[1], first[0]]
    needed = [(c, "station") for s in layout.stations for c in s.cells]
    needed += [(s.access, f"slot {s.id} (rack at x={s.rack[0]}, y={s.rack[1]}) access cell") for s in layout.slots]
    needed += [(c, "home") for c in layout.homes]
    for (x, y), what in needed:
        if label[y, x] != region:
            raise InputError(f"{_where(layout.source, x, y, line_offset)}: {what} cannot be "
                             f"reached from station {layout.stations[0].id}")


def with_slot_capacities(layout: Layout, capacities: list[tuple[int, int, int]], where: str) -> Layout:
    """*layout* with the slot of each rack cell ``(x, y, capacity)`` holding *capacity* units.

    *where* prefixes messages (the key, e.g. ``layout.slot_capacities``); a cell
    that is not a rack cell is an input error naming the entry.
    """
    by_rack = {s.rack: i for i, s in enumerate(layout.slots)}
    slots = list(layout.slots)
    for n, (x, y, capacity) in enumerate(capacities):
        i = by_rack.get((x, y))
        if i is None:
            raise InputError(f"{where}.{n}: cell x={x}, y={y} is not a rack cell 'R' of the layout")
        slots[i] = replace(slots[i], capacity=capacity)
    return replace(layout, slots=tuple(slots))


def read_layout_file(path, *, slot_capacity: int = 50, outbound_stations: int = 2,
                     inbound_stations: int = 1) -> Layout:
    """Read a layout file: MovingAI if it starts with a ``type`` header, else layout text."""
    path, text = _read_map(path)
    if _is_movingai(text):
        return parse_movingai(text, str(path), slot_capacity=slot_capacity,
                              outbound_stations=outbound_stations, inbound_stations=inbound_stations)
    return parse_layout_text(text, str(path), slot_capacity=slot_capacity)
