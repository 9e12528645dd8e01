"""The source lines behind FILE:LINE errors (renderer/scene/locate.py KeyLines) over generated TOML documents (tier:
unit): keys before the first header, tables, arrays of tables, dotted keys, values spanning lines (nested arrays,
inline tables on their own lines), comments holding brackets, quotes and '#', strings holding brackets and '#'.
Each document is written by the generator with the line of every key recorded as it is written, parsed by tomllib
(so it is valid TOML), and every recorded key is looked up. A fresh seed each run, printed."""

from __future__ import annotations

import os
import random
import tomllib

import pytest

from renderer.scene.locate import KeyLines

pytestmark = pytest.mark.unit

SEED = int.from_bytes(os.urandom(4), "big")
COMMENTS = ["# a plain remark", "# brackets ] ] } in a comment", "# opens [ [ { here", "# 'quote\" and # again",
            "#", "# [[objects]] looks like a header"]
STRINGS = ['"plain"', '"a # inside"', '"[ unbalanced"', '"} and ]"', "'single # [quoted]'", '"esc \\" ] #"',
           "'[ open'", "'} close'"]


class _Writer:
    def __init__(self, rng: random.Random):
        self.rng, self.lines, self.expected = rng, [], {}

    def emit(self, text: str) -> int:
        self.lines.append(text)
        return len(self.lines)

    def comment(self) -> str:
        return ("  " + self.rng.choice(COMMENTS)) if self.rng.random() < 0.4 else ""

    def scalar(self) -> str:
        return self.rng.choice([str(self.rng.randint(-9, 99)), f"{self.rng.uniform(-5, 5):.3f}", "true",
                                self.rng.choice(STRINGS)])

    def inline_table(self, owner: tuple, line: int, inner_seen: set) -> str:
        """An inline table on one line; its keys are recorded at `line` the first time each name occurs."""
        pairs = []
        for name in self.rng.sample(["axis", "degrees", "scale", "offset"], self.rng.randint(1, 3)):
            value = (f"[{self.scalar()}, {self.scalar()}]" if self.rng.random() < 0.4 else self.scalar())
            pairs.append(f"{name} = {value}")
            if name not in inner_seen:
                inner_seen.add(name)
                self.expected.setdefault(owner + (name,), line)
        return "{" + ", ".join(pairs) + "}"

    def pair(self, table: tuple, name: str):
        owner = table + (name,)
        kind = self.rng.random()
        if kind < 0.4:  # one line
            line = self.emit(f"{name} = {self.scalar()}{self.comment()}")
        elif kind < 0.55:  # an inline table on the key's line
            line = len(self.lines) + 1
            self.emit(f"{name} = {self.inline_table(owner, line, set())}{self.comment()}")
        else:  # an array over several lines: nested arrays and inline tables, comments between
            line = self.emit(f"{name} = [{self.comment()}")
            seen: set = set()
            for _ in range(self.rng.randint(0, 4)):
                here = len(self.lines) + 1
                item = (self.inline_table(owner, here, seen) if self.rng.random() < 0.5 else
                        "[" + ", ".join(self.scalar() for _ in range(self.rng.randint(1, 3))) + "]")
                if self.rng.random() < 0.3:  # a nested array opened on one line, closed on the next
                    self.emit(f"  [{item},{self.comment()}")
                    self.emit(f"   {self.scalar()}],{self.comment()}")
                else:
                    self.emit(f"  {item},{self.comment()}")
            self.emit(f"]{self.comment()}")
        self.expected[owner] = line

    def table_body(self, table: tuple):
        for name in self.rng.sample(["width", "mesh", "transform", "vertices", "name", "color", "values"],
                                    self.rng.randint(1, 4)):
            if self.rng.random() < 0.15:
                self.emit(self.rng.choice(COMMENTS))
            self.pair(table, name)
        if self.rng.random() < 0.3:  # a dotted key
            line = self.emit(f"shaders.defines = {{AMPLITUDE = {self.scalar()}}}{self.comment()}")
            self.expected[table + ("shaders", "defines")] = line
            self.expected.setdefault(table + ("shaders", "defines", "AMPLITUDE"), line)

    def document(self) -> str:
        if self.rng.random() < 0.5:  # keys of the root table, before any header
            self.table_body(())
        for name in self.rng.sample(["output", "camera", "render"], self.rng.randint(1, 3)):
            self.expected[(name,)] = self.emit(f"[{name}]{self.comment()}")
            self.table_body((name,))
        for index in range(self.rng.randint(1, 4)):
            line = self.emit(f"[[objects]]{self.comment()}")
            self.expected.setdefault(("objects",), line)
            self.expected[("objects", index)] = line
            self.table_body(("objects", index))
        return "\n".join(self.lines) + "\n"


@pytest.mark.parametrize("case", range(40))
def test_every_key_of_a_generated_document_is_found_on_its_line(case):
    rng = random.Random(f"{SEED}-{case}")
    writer = _Writer(rng)
    text = writer.document()
    tomllib.loads(text)  # the generator writes valid TOML
    lines = KeyLines(text)
    wrong = {path: (lines.line_of(path), line) for path, line in writer.expected.items()
             if lines.line_of(path) != line}
    assert not wrong, f"seed {SEED} case {case}: (found, written) {wrong}\n{text}"


def test_a_path_not_written_falls_back_to_its_nearest_written_ancestor():
    text = "[camera]\neye = [0, 0, 3]\n\n[[objects]]\nmesh = \"cube\"\ntransform = [\n  {scale = 2},\n]\n"
    lines = KeyLines(text)
    assert lines.line_of(("camera", "fov_y")) == 1
    assert lines.line_of(("objects", 0, "transform", 0, "scale")) == 7
    assert lines.line_of(("objects", 0, "material")) == 4
    assert lines.line_of(("lights", 0)) is None
