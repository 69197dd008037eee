"""Grid model of a warehouse: free cells, racks and their slots, stations, homes.

Two text formats are read:

* the project's layout text, one character a cell::

    .  free floor            #  wall or blocked cell
    R  rack cell (blocked) holding one storage slot
    P  outbound pick/pack station cell (free)
    D  inbound dock cell (free)
    H  robot home / parking cell (free)
    C  battery charger (free: a robot stands on it to charge)
    w  walkway: free floor that humans keep to (if any ``w`` exists)

* MovingAI ``.map`` files (header ``type``/``height``/``width``/``map``;
  ``.`` and ``G`` free, ``@ O T W`` blocked), whose slots and stations are
  derived by :func:`derive_features`.

Chargers are ``C`` cells, or (``chargers`` > 0, on a layout without any)
derived by :func:`place_chargers`.

A slot is a rack cell with a free 4-neighbour; its access cell is the first
free neighbour in the order north, south, west, east. Adjacent station cells
of one kind form one station whose capacity is its number of cells.

The grid's size is checked against the ``grid_cells`` limit before any
per-cell work (from the MovingAI header, or line count x width), and every
per-cell step is a numpy array operation, so the largest allowed grid reads in
about a second.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Callable

import numpy as np

from . import limits
from .errors import InputError
from .inputfiles import read_input

Cell = tuple[int, int]  # (x, y): x = column, y = row, (0, 0) top-left

LAYOUT_CHARS = {".": "free", "#": "wall", "R": "rack", "P": "outbound", "D": "inbound",
                "H": "home", "w": "walkway", "C": "charger"}
MOVINGAI_FREE = set(".G")
MOVINGAI_BLOCKED = set("@OTW")
NEIGHBOURS = ((0, -1), (0, 1), (-1, 0), (1, 0))  # north, south, west, east


@dataclass(frozen=True, slots=True)  # slots: a grid of a million cells makes hundreds of thousands, 3x faster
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
    chargers: tuple[Cell, ...] = ()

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
        rows = _rows(np.where(self.free, ord("."), ord("@")))
        return f"type octile\nheight {self.height}\nwidth {self.width}\nmap\n" + "\n".join(rows) + "\n"

    def to_text(self) -> str:
        """The grid in the project's layout text."""
        return "\n".join(self.chars) + "\n"


def _rows(codes: np.ndarray) -> list[str]:
    """Rows of text from a (height, width) array of character codes."""
    h, w = codes.shape
    return np.ascontiguousarray(codes, dtype=np.uint32).view(f"<U{w}").reshape(h).tolist()


def _codes(lines: list[str]) -> np.ndarray:
    """The (height, width) character codes of equally long *lines*."""
    w = len(lines[0])
    return np.array(lines, dtype=f"<U{w}").view(np.uint32).reshape(len(lines), w)


def _first_unknown(codes: np.ndarray, known: str) -> tuple[int, int] | None:
    """(x, y) of the first cell, row-major, whose character is not in *known*."""
    table = np.zeros(129, dtype=bool)
    table[[ord(c) for c in known]] = True
    bad = ~table[np.minimum(codes, 128)]
    if not bad.any():
        return None
    y, x = divmod(int(np.argmax(bad.ravel())), codes.shape[1])
    return x, y


def _check_size(source: str, width: int, height: int, what: str) -> None:
    """The grid keeps to the ``grid_cells`` limit: checked before any per-cell work."""
    limits.check("grid_cells", width * height, f"{source}: {what} {width:,} x {height:,} cells")


def _check_lines(text: str, source: str) -> None:
    """A grid file has no more lines than a grid may have cells (checked before any per-line work)."""
    limits.check("grid_cells", text.count("\n") + 1, f"{source}: lines (a grid has at least one cell a line)")


def _lines(text: str, source: str, line_offset: int = 0) -> tuple[list[str], int]:
    """Lines of a grid, checked to be rectangular and within the size limit, and the blank lines dropped at its top.

    Trailing whitespace (``\r`` included) is ignored, and so are blank lines
    before and after the grid; the count of leading ones keeps messages on the
    file's own line numbers.
    """
    _check_lines(text, source)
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
    _check_size(source, width, len(lines), "the layout is")
    top = 1 + line_offset + lead
    for row, ln in enumerate(lines):
        if len(ln) != width:
            raise InputError(f"{source}: layout line {row + top} has {len(ln)} cells, "
                             f"line {top} has {width}: the map must be rectangular")
    return lines, lead


def _where(source: str, x: int, y: int, line_offset: int = 0) -> str:
    return f"{source}: line {y + 1 + line_offset}, column {x + 1} (cell x={x}, y={y})"


def _layout_codes(text: str, source: str, line_offset: int = 0) -> tuple[list[str], np.ndarray, int]:
    """Checked rows of layout text, their character codes, and the blank lines dropped at the top."""
    lines, lead = _lines(text, source, line_offset)
    codes = _codes(lines)
    bad = _first_unknown(codes, "".join(LAYOUT_CHARS))
    if bad:
        x, y = bad
        known = " ".join(repr(c) for c in LAYOUT_CHARS)
        raise InputError(f"{_where(source, x, y, line_offset + lead)}: unknown character "
                         f"{lines[y][x]!r} (known: {known})")
    return lines, codes, lead


def parse_layout_text(text: str, source: str = "<layout>", *, slot_capacity: int = 50,
                      line_offset: int = 0, chargers: int = 0) -> Layout:
    """Read the project's layout text into a validated :class:`Layout` (*chargers*: derived, see :func:`place_chargers`)."""
    lines, codes, lead = _layout_codes(text, source, line_offset)
    return _build(lines, codes, source, slot_capacity, line_offset + lead, chargers)


def _movingai_free(text: str, source: str) -> tuple[np.ndarray, int]:
    """The free cells of a MovingAI map, and the number of header lines."""
    _check_lines(text, source)
    raw = text.replace("\r", "").split("\n")
    header: dict[str, str] = {}
    i = 0
    while i < len(raw) and raw[i].strip().lower() != "map":
        parts = raw[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        elif raw[i].strip():
            raise InputError(f"{source}: line {i + 1}: expected a header line "
                             f"'type|height|width VALUE' or 'map', got {raw[i][:80]!r}")
        i += 1
    if i == len(raw):
        raise InputError(f"{source}: no 'map' line: not a MovingAI map")
    try:
        height, width = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise InputError(f"{source}: the header needs integer 'height' and 'width' lines") from None
    if height < 1 or width < 1:
        raise InputError(f"{source}: height and width must be positive")
    _check_size(source, width, height, "the map's header says")
    first = i + 1
    lines = [ln.rstrip() for ln in raw[first:first + height]]
    if len(lines) < height or any(not ln for ln in lines):
        raise InputError(f"{source}: the header says height {height}, "
                         f"but only {sum(1 for ln in lines if ln)} map rows follow")
    extra = next((n for n in range(first + height, len(raw)) if raw[n].strip()), None)
    if extra is not None:
        raise InputError(f"{source}: line {extra + 1}: more map rows than the header's height {height}")
    for y, ln in enumerate(lines):
        if len(ln) != width:
            raise InputError(f"{source}: line {first + y + 1} has {len(ln)} cells, "
                             f"the header says width {width}")
    codes = _codes(lines)
    bad = _first_unknown(codes, "".join(MOVINGAI_FREE | MOVINGAI_BLOCKED))
    if bad:
        x, y = bad
        raise InputError(f"{_where(source, x, y, first)}: unknown map character {lines[y][x]!r} "
                         f"(free: . G; blocked: @ O T W)")
    free = (codes == ord(".")) | (codes == ord("G"))
    if not free.any():
        raise InputError(f"{source}: the map has no free cell")
    return free, first


def parse_movingai_grid(text: str, source: str = "<map>") -> tuple[list[str], int]:
    """A MovingAI map as rows of ``.``/``#``, and the number of header lines."""
    free, first = _movingai_free(text, source)
    return _rows(np.where(free, ord("."), ord("#"))), first


def parse_movingai(text: str, source: str = "<map>", *, slot_capacity: int = 50,
                   outbound_stations: int = 2, inbound_stations: int = 1, chargers: int = 0) -> Layout:
    """Read a MovingAI ``.map``; slots, stations and *chargers* are derived (see :func:`derive_features`)."""
    free, first = _movingai_free(text, source)
    codes = derive_features(free, outbound_stations, inbound_stations)
    return _build(_rows(codes), codes, source, slot_capacity, first, chargers)


def grid_only(free: np.ndarray, source: str) -> Layout:
    """A bare grid with no slots or stations (for path queries)."""
    chars = tuple(_rows(np.where(free, ord("."), ord("#"))))
    return Layout(free=free, slots=(), stations=(), homes=(), walkways=(), source=source, chars=chars)


def read_grid(path) -> Layout:
    """Any map file as a bare grid: MovingAI or layout text, not checked for stations."""
    path, text = _read_map(path)
    if _is_movingai(text):
        free, _ = _movingai_free(text, str(path))
    else:
        _, codes, _ = _layout_codes(text, str(path))
        free = _kinds_free(codes)
        if not free.any():
            raise InputError(f"{path}: the map has no free cell")
    return grid_only(free, str(path))


def _kinds_free(codes: np.ndarray) -> np.ndarray:
    """Free cells of layout-text codes: everything but walls and racks."""
    return (codes != ord("#")) & (codes != ord("R"))


def _read_map(path):
    """(path, text) of a map file; an unreadable or too large file is an input error."""
    from pathlib import Path
    return Path(path), read_input(path, "the map")


def _is_movingai(text: str) -> bool:
    first = text.lstrip()[:200].split("\n", 1)[0].strip().lower()
    return first.startswith("type") or first.startswith("height")


def derive_features(free: np.ndarray, outbound: int, inbound: int) -> np.ndarray:
    """Mark slots and stations on a free/blocked grid: the character codes of its layout text.

    Slots: every blocked cell off the map's border with a free 4-neighbour
    becomes a rack cell (``R``). Stations: the free cells of the leftmost
    free column become ``outbound`` candidates and those of the rightmost
    free column ``inbound`` candidates; *outbound* and *inbound* single-cell
    stations are placed evenly spaced along them, never adjacent (fewer if the
    column is too short). Free pockets cut off from
    the largest free region are treated as blocked.
    """
    from .distances import components
    label = components(free)
    main = np.bincount(label.ravel())[1:].argmax() + 1
    free = label == main
    out = np.where(free, ord("."), ord("#")).astype(np.uint32)
    interior = np.zeros_like(free)
    interior[1:-1, 1:-1] = True
    rack = ~free & interior & (_shifted(free, 0, -1) | _shifted(free, 0, 1) | _shifted(free, -1, 0)
                               | _shifted(free, 1, 0))
    out[rack] = ord("R")
    cols = np.nonzero(free.any(axis=0))[0]
    for kind, n, col in (("P", outbound, cols[0]), ("D", inbound, cols[-1])):
        ys = np.nonzero(free[:, col])[0]
        if n <= 0:
            continue
        out[_spaced(ys.tolist(), n), col] = ord(kind)
    return out


def _shifted(free: np.ndarray, dx: int, dy: int) -> np.ndarray:
    """``free`` read at (x + dx, y + dy) for every cell (False off the grid)."""
    padded = np.pad(free, 1, constant_values=False)
    h, w = free.shape
    return padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w]


def _spaced(cells: list[int], n: int) -> list[int]:
    """Up to *n* evenly spaced entries of *cells*, no two adjacent (they would merge into one station).

    Interior positions first (away from the corners); if they crowd, the whole
    column including its ends; if even that crowds, as many as fit.
    """
    n = min(n, len(cells))  # more would crowd anyway (and would cost memory for nothing)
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


def _build(lines: list[str], codes: np.ndarray, source: str, slot_capacity: int, line_offset: int,
           chargers: int = 0) -> Layout:
    """Turn checked character rows (and their codes) into a Layout and validate reachability."""
    free = _kinds_free(codes)
    if not free.any():
        raise InputError(f"{source}: the map has no free cell")
    if chargers:
        if (codes == ord("C")).any():
            raise InputError(f"{source}: the layout marks 'C' chargers and layout.chargers asks for {chargers} "
                             f"more: give one or the other")
        codes = place_chargers(codes, free, chargers, source)
        lines = _rows(codes)
    slots = _slots(codes == ord("R"), free, source, slot_capacity, line_offset)
    stations = tuple(s for kind, prefix, ch in (("outbound", "out", "P"), ("inbound", "in", "D"))
                     for s in _stations(codes == ord(ch), kind, prefix))
    if not stations:
        raise InputError(f"{source}: the layout has no station: mark at least one outbound "
                         f"'P' or inbound 'D' cell")
    layout = Layout(free=free, slots=slots, stations=stations, homes=_cells(codes == ord("H")),
                    walkways=_cells(codes == ord("w")), source=source, chars=tuple(lines),
                    chargers=_cells(codes == ord("C")))
    _check_reachable(layout, line_offset)
    return layout


def place_chargers(codes: np.ndarray, free: np.ndarray, n: int, source: str = "<layout>") -> np.ndarray:
    """*codes* with *n* floor cells made chargers ``C``: a deterministic rule.

    Candidates are plain floor cells (``.``) of the largest free region that
    are no slot access cell and no neighbour of a station; they rank nearest
    the grid's edge first, then on open floor (most free 8-neighbours), then
    row-major; no two chargers are 8-adjacent. Fewer than *n* found is an
    input error naming ``layout.chargers``.
    """
    from .distances import components
    label = components(free)
    main = np.bincount(label.ravel())[1:].argmax() + 1
    h, w = free.shape
    station = (codes == ord("P")) | (codes == ord("D"))
    near_station = station | _shifted(station, 0, -1) | _shifted(station, 0, 1) | _shifted(station, -1, 0) \
        | _shifted(station, 1, 0)
    rack = codes == ord("R")
    access = _shifted(rack, 0, -1) | _shifted(rack, 0, 1) | _shifted(rack, -1, 0) | _shifted(rack, 1, 0)
    ok = (codes == ord(".")) & (label == main) & ~near_station & ~access
    ys, xs = np.nonzero(ok)
    edge = np.minimum(np.minimum(xs, w - 1 - xs), np.minimum(ys, h - 1 - ys))
    padded = np.pad(free, 1)
    openness = sum(padded[1 + dy:1 + dy + h, 1 + dx:1 + dx + w] for dy in (-1, 0, 1) for dx in (-1, 0, 1))[ys, xs]
    out = codes.copy()
    chosen: list[Cell] = []
    for k in np.lexsort((xs, ys, -openness, edge)):
        x, y = int(xs[k]), int(ys[k])
        if all(max(abs(x - cx), abs(y - cy)) > 1 for cx, cy in chosen):
            chosen.append((x, y))
            out[y, x] = ord("C")
            if len(chosen) == n:
                return out
    raise InputError(f"{source}: layout.chargers: room for {len(chosen)} chargers on this layout, not {n}")


def _cells(mask: np.ndarray) -> tuple[Cell, ...]:
    """The cells of *mask*, row-major."""
    ys, xs = np.nonzero(mask)
    return tuple(zip(xs.tolist(), ys.tolist()))


def _slots(rack: np.ndarray, free: np.ndarray, source: str, capacity: int, line_offset: int) -> tuple[Slot, ...]:
    """One slot per rack cell, row-major, used from its first free neighbour in the order N, S, W, E."""
    ys, xs = np.nonzero(rack)
    ax, ay = np.full(len(xs), -1), np.full(len(xs), -1)
    for dx, dy in reversed(NEIGHBOURS):  # the first free neighbour wins: assign in reverse order
        ok = _shifted(free, dx, dy)[ys, xs]
        ax[ok], ay[ok] = xs[ok] + dx, ys[ok] + dy
    if (ax < 0).any():
        i = int(np.argmax(ax < 0))
        raise InputError(f"{_where(source, int(xs[i]), int(ys[i]), line_offset)}: rack cell 'R' has no "
                         f"free neighbour, so its slot cannot be used (make it '#')")
    return tuple(Slot(f"slot-{i}", rack_cell, access, capacity) for i, (rack_cell, access) in
                 enumerate(zip(zip(xs.tolist(), ys.tolist()), zip(ax.tolist(), ay.tolist()))))


def _stations(mask: np.ndarray, kind: str, prefix: str) -> list[Station]:
    """4-adjacent cells of *mask* grouped into stations, numbered in the row-major order of their first cell."""
    from .distances import components
    label = components(mask)
    flat = np.flatnonzero(mask)  # row-major
    if not len(flat):
        return []
    labels = label.ravel()[flat]
    _, first = np.unique(labels, return_index=True)
    rank = np.empty(labels.max() + 1, dtype=np.int64)
    rank[labels[np.sort(first)]] = np.arange(len(first))
    order = np.argsort(rank[labels], kind="stable")  # by station, row-major within each
    h, w = mask.shape
    ys, xs = np.divmod(flat[order], w)
    bounds = np.cumsum(np.bincount(rank[labels], minlength=len(first)))[:-1]
    groups = np.split(np.stack([xs, ys], axis=1), bounds)
    return [Station(f"{prefix}-{n}", kind, tuple(map(tuple, g.tolist()))) for n, g in enumerate(groups)]


def _check_reachable(layout: Layout, line_offset: int) -> None:
    """Every station, slot access cell and home lies in one connected region."""
    from .distances import components
    label = components(layout.free)
    first = layout.stations[0].cells[0]
    region = label[first[1], first[0]]
    groups = [([c for s in layout.stations for c in s.cells], lambda i, cells: "station"),
              ([s.access for s in layout.slots],
               lambda i, cells: (f"slot {layout.slots[i].id} (rack at x={layout.slots[i].rack[0]}, "
                                 f"y={layout.slots[i].rack[1]}) access cell")),
              (list(layout.homes), lambda i, cells: "home"),
              (list(layout.chargers), lambda i, cells: "charger 'C'")]
    for x, y in layout.chargers:
        if not layout.neighbours((x, y)):
            raise InputError(f"{_where(layout.source, x, y, line_offset)}: charger 'C' is walled in (no free "
                             f"neighbour), so no robot can reach it")
    for cells, what in groups:
        if not cells:
            continue
        xy = np.array(cells)
        bad = label[xy[:, 1], xy[:, 0]] != region
        if bad.any():
            i = int(np.argmax(bad))
            x, y = cells[i]
            raise InputError(f"{_where(layout.source, x, y, line_offset)}: {what(i, cells)} cannot be "
                             f"reached from station {layout.stations[0].id}")


def with_slot_capacities(layout: Layout, capacities: list[tuple[int, int, int]],
                         where: Callable[[str], str] = lambda key: f"key {key}") -> Layout:
    """*layout* with the slot of each rack cell ``(x, y, capacity)`` holding *capacity* units.

    A cell that is not a rack cell is an input error naming the entry, its key
    ``layout.slot_capacities.N`` prefixed by ``where(key)`` (e.g. the file and line).
    """
    by_rack = {s.rack: i for i, s in enumerate(layout.slots)}
    slots = list(layout.slots)
    for n, (x, y, capacity) in enumerate(capacities):
        i = by_rack.get((x, y))
        if i is None:
            raise InputError(f"{where(f'layout.slot_capacities.{n}')}: cell x={x}, y={y} is not a rack cell 'R' "
                             f"of the layout")
        slots[i] = replace(slots[i], capacity=capacity)
    return replace(layout, slots=tuple(slots))


def read_layout_file(path, *, slot_capacity: int = 50, outbound_stations: int = 2,
                     inbound_stations: int = 1, chargers: int = 0) -> Layout:
    """Read a layout file: MovingAI if it starts with a ``type`` header, else layout text."""
    path, text = _read_map(path)
    if _is_movingai(text):
        return parse_movingai(text, str(path), slot_capacity=slot_capacity, outbound_stations=outbound_stations,
                              inbound_stations=inbound_stations, chargers=chargers)
    return parse_layout_text(text, str(path), slot_capacity=slot_capacity, chargers=chargers)
