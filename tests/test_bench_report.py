"""`renderer bench`'s report as a reader sees it (tier: unit): the text of a real `--peers --quick` run's JSON
(tests/data/bench_quick.json, kept as it was written) against its record (tests/data/bench_report.txt), and the
figures the text gives worked out from the JSON's samples. The record is the wording: a change to it is made
on purpose, by running this file (`python tests/test_bench_report.py`), and reviewed in its diff.
"""

from __future__ import annotations

import json
import re
import statistics
import sys
from pathlib import Path

import pytest

from renderer.bench import report

pytestmark = pytest.mark.unit

DATA = Path(__file__).resolve().parent / "data"
RUN = DATA / "bench_quick.json"
RECORD = DATA / "bench_report.txt"


def _run() -> dict:
    return json.loads(RUN.read_text())


def test_the_report_of_a_run_is_the_recorded_text():
    assert report.format_report(_run()) == RECORD.read_text().rstrip("\n"), (
        "the report's text changed (if on purpose: python tests/test_bench_report.py)")


def test_the_heading_gives_the_run_and_both_loads():
    run = _run()
    m = run["machine"]
    head = report.format_report(run).splitlines()[0]
    assert head == (f"# renderer bench --peers, {m['date']}, {m['cpu']}, {m['cores']} cores, LP_NUM_THREADS="
                    f"{m['lp_num_threads']}, quick run, load average {m['load_start']} at the start, "
                    f"{m['load_end']} at the end")
    assert m["load_start"] != m["load_end"]  # the run tells the two apart


def test_each_cases_ratio_is_the_median_of_ours_over_the_peers_per_repetition():
    """docs/performance.md: the ratio ours/peer is taken per repetition and its median printed (ours faster:
    below 1). Worked out from the repetitions' medians in the JSON, for every case and peer the text lists."""
    run = _run()
    text = report.format_report(run)
    checked = 0
    for case in run["cases"]:
        ours = case["peers"]["ours"]["rep_medians_ms"]
        block = report.format_case(case)
        assert block in text
        for name, peer in case["peers"].items():
            if name == "ours" or not peer.get("rep_medians_ms"):
                continue
            per_rep = [a / b for a, b in zip(ours, peer["rep_medians_ms"], strict=False) if b > 0]
            line = re.search(rf"^  {name}\s.*\s(\d+\.\d{{3}})\s+\(([\d. ]+)\)", block, re.MULTILINE)
            assert line, (case["name"], name, block)
            shown = [float(v) for v in line.group(2).split()]
            # The JSON keeps each repetition's median to the microsecond and the text prints the ratio to
            # three decimals: worked out again, it is the printed one to within those roundings.
            ratio = statistics.median(per_rep)
            assert abs(float(line.group(1)) - ratio) <= 5e-4 + 2e-3 * ratio, (case["name"], name)
            assert len(shown) == len(per_rep) and all(abs(a - b) <= 0.011 for a, b in zip(shown, per_rep, strict=True))
            checked += 1
    assert checked >= 10


def test_the_plot_of_a_run_is_drawn(tmp_path):
    pytest.importorskip("matplotlib", reason="the bench extra")
    out = tmp_path / "bench.png"
    report.plot(_run(), str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


if __name__ == "__main__":
    RECORD.write_text(report.format_report(_run()) + "\n")
    print(f"wrote {RECORD}", file=sys.stderr)


def test_bench_writes_the_json_and_the_plot_each_where_asked(tmp_path, monkeypatch, capsys):
    """docs/cli.md: `renderer bench [--peers] ... [--json OUT.json] [--plot OUT.png]`: the run's figures as JSON
    at the one, the plot at the other, the report on stdout (the run itself replaced by the recorded one)."""
    import argparse

    pytest.importorskip("matplotlib", reason="the bench extra")
    from renderer.bench import cli, harness

    run = _run()
    monkeypatch.setattr(harness, "run_benchmark", lambda names, quick, log: run)
    parser = argparse.ArgumentParser()
    cli.add_parser(parser.add_subparsers(dest="command"))
    out_json, out_png = tmp_path / "run.json", tmp_path / "run.png"
    assert cli.run(parser.parse_args(["bench", "--peers", "--json", str(out_json), "--plot", str(out_png)])) == 0
    assert json.loads(out_json.read_text()) == run
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert report.format_report(run) in capsys.readouterr().out
