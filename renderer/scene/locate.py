"""Source lines for TOML keys, so validation errors can say FILE:LINE.

tomllib gives values but no positions. This scanner reads the raw text once and
maps key paths such as ("objects", 1, "transform") to the line where that key is
written. It understands table headers, arrays of tables, dotted keys and the
`name =` pairs inside inline tables; values spanning several lines keep the line
where their key starts. It hands `KeyLines.line_of(path)` to the loader.
"""

from __future__ import annotations

import re

_HEADER = re.compile(r"^\s*(\[\[?)\s*([A-Za-z0-9_.\-\" ]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-\"]+(?:\s*\.\s*[A-Za-z0-9_\-\"]+)*)\s*=")
# A key starts where no key character precedes it: without the look-behind the scan restarts inside every
# long word and takes quadratic time (a 40,000-letter string took 12-21 s).
_INNER_KEY = re.compile(r"(?<![A-Za-z0-9_\-])([A-Za-z_][A-Za-z0-9_\-]*)\s*=")


def _split_dotted(text: str) -> tuple[str, ...]:
    return tuple(part.strip().strip('"') for part in text.split("."))


class KeyLines:
    """Key path -> 1-based line number, for one TOML document."""

    def __init__(self, text: str):
        self._lines: dict[tuple, int] = {}
        self._array_counts: dict[tuple, int] = {}
        table: tuple = ()
        value_owner: tuple | None = None  # the key whose value spans the current line
        depth = 0  # open brackets of a value continued from earlier lines
        for number, raw in enumerate(text.splitlines(), start=1):
            line = _strip_comment(raw)
            if not line.strip():
                continue
            rest = line
            if depth == 0:
                header = _HEADER.match(line)
                if header:
                    name = _split_dotted(header.group(2))
                    if header.group(1) == "[[":
                        index = self._array_counts.get(name, 0)
                        self._array_counts[name] = index + 1
                        self._lines.setdefault(name, number)
                        table = name + (index,)
                    else:
                        table = name
                    self._lines.setdefault(table, number)
                    value_owner = None
                    continue
                key = _KEY.match(line)
                if key:
                    value_owner = table + _split_dotted(key.group(1))
                    self._lines.setdefault(value_owner, number)
                    rest = line[key.end():]
            if value_owner is not None:
                for inner in _INNER_KEY.finditer(rest):
                    self._lines.setdefault(value_owner + (inner.group(1),), number)
            depth = max(0, depth + _bracket_balance(rest))

    def written_at(self, path: tuple) -> int | None:
        """Line of the key at `path` if the document writes that key itself (no ancestor's line)."""
        return self._lines.get(tuple(path))

    def line_of(self, path: tuple) -> int | None:
        """Line of the key at `path`, else of its nearest written ancestor."""
        path = tuple(path)
        if path in self._lines:
            return self._lines[path]
        # Inside inline values list indices are not tracked: try the path without them.
        for cut in range(len(path), 0, -1):
            head = path[:cut]
            if head in self._lines:
                tail = tuple(p for p in path[cut:] if not isinstance(p, int))
                for k in range(len(tail), 0, -1):
                    if head + tail[:k] in self._lines:
                        return self._lines[head + tail[:k]]
                return self._lines[head]
        return None


def _scan(line: str):
    """(index, character) of each character of `line` outside its strings, then (index, "#") where a comment
    starts, if one does: a basic string ("...") ends at an unescaped quote (a backslash escapes the next
    character), a literal string ('...') at the next single quote."""
    quote = None
    escaped = False
    for i, ch in enumerate(line):
        if quote:
            if escaped:
                escaped = False
            elif ch == "\\" and quote == '"':
                escaped = True
            elif ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        else:
            yield i, ch
            if ch == "#":
                return


def _bracket_balance(text: str) -> int:
    if '"' not in text and "'" not in text:  # no strings: count directly (a 60,000-vertex line is common)
        return text.count("[") + text.count("{") - text.count("]") - text.count("}")
    balance = 0
    for _, ch in _scan(text):
        if ch in "[{":
            balance += 1
        elif ch in "]}":
            balance -= 1
    return balance


def _strip_comment(line: str) -> str:
    if '"' not in line and "'" not in line:
        return line.partition("#")[0]
    for i, ch in _scan(line):
        if ch == "#":
            return line[:i]
    return line
