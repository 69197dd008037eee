"""``--set KEY=VALUE`` overrides, and where each scenario key came from (a file line or a flag) for messages."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from . import yamlfile
from .errors import InputError, cut, shown

PATH_KEYS = ("layout.map", "orders.replay.file", "orders.lifelong.cells", "orders.lorr.problem")
"""Keys whose value is a file path: relative to the scenario file, or to the cwd in ``--set``."""
LAYOUT_SOURCES = ("map", "text", "generate")
MAX_LISTED = 20
"""validation problems listed one a line at most; the rest are counted"""


class Flagged(str):
    """A ``KEY=VALUE`` override that a dedicated flag gave (``--seed 5`` is ``seed=5``): messages name *flag*."""
    flag: str

    def __new__(cls, text: str, flag: str):
        obj = super().__new__(cls, text)
        obj.flag = flag
        return obj

    def __reduce__(self):
        return Flagged, (str(self), self.flag)


def flagged(flag: str, key: str, value: Any) -> Flagged:
    """The override ``key=value`` of the command-line *flag* (e.g. ``flagged("--seed", "seed", 5)``); the value
    keeps its type (``--routing on`` is the text ``on``, ``--duration inf`` a number)."""
    return Flagged(f"{key}={yamlfile.yaml_value(value)}", f"{flag} {cut(str(value))}")


@dataclass
class Origins:
    """Where each key of a scenario came from: its file's lines, and the overrides applied over them."""
    source: str = "<scenario>"
    lines: dict[str, int] = field(default_factory=dict)
    """dotted key -> line in the file"""
    overrides: list[tuple[tuple[str, ...], str]] = field(default_factory=list)
    """(key parts, the flag that set it), in the order applied"""

    def _flag(self, loc: tuple) -> str | None:
        """The last override that set *loc* or a section holding it."""
        parts = tuple(str(p) for p in loc)
        hits = [flag for key, flag in self.overrides if parts[:len(key)] == key]
        return hits[-1] if hits else None

    def line(self, loc: tuple) -> int | None:
        """The file line of *loc*, or of the nearest section holding it that the file has."""
        parts = [str(p) for p in loc]
        for n in range(len(parts), 0, -1):
            hit = self.lines.get(".".join(parts[:n]))
            if hit:
                return hit
        return None

    def where(self, loc: tuple | str) -> str:
        """``<file>, line N``, or ``<file>, <flag>`` when an override set it, or ``<file>`` when defaulted."""
        loc = tuple(loc.split(".")) if isinstance(loc, str) else loc
        flag = self._flag(loc)
        if flag:
            return f"{self.source}, {flag}"
        line = self.line(loc) if loc else None
        return f"{self.source}, line {line}" if line else self.source

    def key(self, key: str) -> str:
        """``<where>: key <key>``: the prefix of a message about one key."""
        return f"{self.where(key)}: key {key}"


def key_lines(node: yaml.Node | None) -> dict[str, int]:
    """Dotted key -> line of every key and list item of a composed document (a node is walked once)."""
    lines: dict[str, int] = {}
    seen: set[int] = set()
    stack: list[tuple[str, yaml.Node | None]] = [("", node)]
    while stack:
        prefix, current = stack.pop()
        if current is None or id(current) in seen:
            continue
        seen.add(id(current))
        if isinstance(current, yaml.MappingNode):
            items = [(getattr(k, "value", None), k, v) for k, v in current.value]
        elif isinstance(current, yaml.SequenceNode):
            items = [(str(i), v, v) for i, v in enumerate(current.value)]
        else:
            continue
        for name, mark_node, child in items:
            if not isinstance(name, str):
                continue
            dotted = f"{prefix}.{name}" if prefix else name
            lines.setdefault(dotted, mark_node.start_mark.line + 1)
            stack.append((dotted, child))
    return lines


def parse_value(text: str, flag: str) -> Any:
    """A ``--set`` value: a YAML scalar or flow collection (strict and bounded), else the text itself."""
    try:
        return yamlfile.load(text, flag)[0]
    except yamlfile.BrokenYAML:
        return text


def apply_overrides(data: dict, overrides: list[str], source: str, origins: Origins | None = None) -> dict:
    """Apply ``KEY=VALUE`` dotted overrides to raw scenario data; each is recorded in *origins*."""
    for item in overrides:
        key, sep, value = item.partition("=")
        flag = getattr(item, "flag", None) or f"--set {shown(str(item))[1:-1]}"
        if not sep or not key.strip():
            raise InputError(f"{flag}: expected KEY=VALUE, e.g. robots.count=50")
        parts = key.strip().split(".")
        node = data
        for i, part in enumerate(parts[:-1]):
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise InputError(f"--set {shown(key)[1:-1]}: {'.'.join(parts[:i + 1])} is not a section")
            node = child
        if len(parts) > 1 and parts[0] == "layout" and parts[1] in LAYOUT_SOURCES:
            for other in LAYOUT_SOURCES:
                if other != parts[1] and isinstance(data.get("layout"), dict):
                    data["layout"].pop(other, None)
        value = parse_value(value, flag)
        if ".".join(parts) in PATH_KEYS and isinstance(value, str):
            value = str(Path(value).absolute())  # a path typed on the command line is relative to the cwd
        node[parts[-1]] = value
        if origins is not None:
            origins.overrides.append((tuple(parts), flag))
    return data


def format_validation(err: ValidationError, origins: Origins) -> str:
    """One line per pydantic error (the first :data:`MAX_LISTED`): where, dotted key, message."""
    out = []
    errors = err.errors(include_url=False, include_input=False)
    for e in errors[:MAX_LISTED]:
        loc = tuple(p for p in e["loc"] if not (isinstance(p, str) and p.startswith("function-")))
        extra = getattr((e.get("ctx") or {}).get("error"), "loc", ())
        loc += tuple(extra)
        key = ".".join(str(p) for p in loc)
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown key"
        where = origins.where(loc)
        out.append(f"{where}: key {key}: {msg}" if key else f"{where}: {msg}")
    if len(errors) > MAX_LISTED:
        out.append(f"{origins.source}: and {len(errors) - MAX_LISTED:,} more problems")
    return "\n".join(out)


class KeyedError(ValueError):
    """A validator's error about a key below the field it checks (*loc* is appended to the field's)."""

    def __init__(self, loc: tuple, message: str):
        super().__init__(message)
        self.loc = loc
