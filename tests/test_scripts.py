"""The set-up scripts under pipefail: no pipeline ends in a reader that may stop before its writer is done.

With `set -o pipefail`, `ldd lib | grep -q X` fails whenever grep exits at its match while ldd still writes:
ldd dies of SIGPIPE and the pipeline's status is ldd's. On an idle machine ldd has usually finished first; on
a loaded one the check fails about one time in ten, which is how a clean CI run once refused a good driver.
The scripts take a command's whole output first and search the string instead.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.unit  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SCRIPTS = sorted((ROOT / "scripts").glob("*.sh")) + [ROOT / ".ci" / "run"]

# Readers that can close their end of the pipe early: grep -q/-m/-l, head, sed's q, awk's exit.
EARLY_READER = re.compile(
    r"\|\s*(?:grep\s+(?:-\S*[qml]\S*\b|--quiet|--max-count)|head\b|sed\s+(?:-n\s+)?'?\d*q|awk\s+'[^']*\bexit\b)")


def _code_lines(path: Path):
    for number, line in enumerate(path.read_text().splitlines(), 1):
        code = line.split("#", 1)[0] if line.lstrip().startswith("#") else line
        if code.strip():
            yield number, code


def _early_readers(path: Path):
    return [f"{path.name}:{number}: {code.strip()}" for number, code in _code_lines(path)
            if EARLY_READER.search(code.replace("||", "  "))]


@pytest.mark.parametrize("path", SCRIPTS, ids=lambda p: p.name)
def test_no_pipeline_ends_in_a_reader_that_stops_early(path):
    assert _early_readers(path) == []


@pytest.mark.parametrize("line", [
    'ldd "$lib" | grep -q "libdrm.so.2 => $libdir/" || exit 1',
    'lib="$(find "$tmp" -name x.so | head -n 1)"',
    "dpkg-query -W pkg | grep -m1 installed",
    "ldd x | awk '/drm/ { print; exit }'",
])
def test_the_guard_sees_each_early_reader(tmp_path, line):
    script = tmp_path / "s.sh"
    script.write_text(f"set -euo pipefail\n{line}\n")
    assert len(_early_readers(script)) == 1


def test_an_early_reader_fails_the_pipeline_under_pipefail():
    # What the guard is for, shown directly: a writer still writing when grep -q leaves gets SIGPIPE, and
    # pipefail reports it. The writer writes past the pipe's buffer so the race is certain, not timing.
    script = "set -o pipefail; { echo match; printf '%*s' 1000000 ''; } | grep -q match"
    assert subprocess.run(["bash", "-c", script]).returncode != 0
    taken_whole = "set -o pipefail; out=\"$({ echo match; printf '%*s' 1000000 ''; })\"; [[ $out == match* ]]"
    assert subprocess.run(["bash", "-c", taken_whole]).returncode == 0
