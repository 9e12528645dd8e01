"""The report of `renderer bench --peers`: the results dict of the harness as text, and as a plot.

Takes the JSON-ready dict of renderer/bench/harness.py's run_benchmark (or one case's, or one of
renderer/bench/sequences.py's figures); hands on the lines cli.py prints (medians, ratios ours/peer
pair by pair, the targets met or not) and, with matplotlib, one PNG of the ladders and the ratios.
"""

from __future__ import annotations

import numpy as np

from .base import TOLERANCE
from .peers import PEER_NAMES


def _fmt(value, digits=1, suffix=""):
    return "-" if value is None else f"{value:.{digits}f}{suffix}"


def format_case(case: dict) -> str:
    lines = [f"{case['title']}: {case['triangles']:,} triangles, {case['width']}x{case['height']}, "
             f"{case['frames_per_rep']} frame(s) x {len(next(iter(case['peers'].values())).get('rep_medians_ms', []))}"
             " rep(s)"]
    lines.append(f"  {'peer':<10}{'median ms':>10}{'first ms':>10}{'max diff':>9}  ours/peer  (per repetition)")
    for name, row in case["peers"].items():
        if row["status"] != "ok":
            lines.append(f"  {name:<10}{row['status']}: {row.get('detail', '')}")
            continue
        diff = "-" if name == "ours" else str(row.get("max_diff"))
        extra = ""
        if name == "ours" and "device_ms" in row:
            extra = f"  device {row['device_ms']:.2f} ms, wall/device {row['wall_over_device']:.3f}"
        r = case["ratios"].get(name)
        if r and r["median"] is not None:
            extra = f"  {r['median']:.3f}      ({' '.join(f'{x:.2f}' for x in r['per_rep'])})"
        if row.get("faults_per_frame") is not None:
            extra += f"  page faults/frame {row['faults_per_frame']:.0f}"
        lines.append(f"  {name:<10}{_fmt(row.get('median_ms'), 2):>10}{_fmt(row.get('first_ms')):>10}{diff:>9}"
                     + extra)
    return "\n".join(lines)


def format_report(results: dict) -> str:
    m = results["machine"]
    lines = [f"# renderer bench --peers, {m['date']}, {m['cpu']}, {m['cores']} cores, "
             f"LP_NUM_THREADS={m['lp_num_threads']}, {results['mode']} run"
             + (f", load average {m['load_start']} at the start" if "load_start" in m else "")
             + (f", {m['load_end']} at the end" if "load_end" in m else "")]
    for name, info in results["peers"].items():
        if "unavailable" in info:
            lines.append(f"  {name}: unavailable ({info['unavailable']})")
        else:
            version = info.get("version") or info.get("binding", "")
            lines.append(f"  {name}: {info.get('device', '')} / {info.get('api', '')} / {version}"
                         + (f" / setup {info['setup_ms']:.0f} ms" if "setup_ms" in info else ""))
    lines.append("")
    for case in results["cases"]:
        lines.append(format_case(case))
    steady = results.get("steady")
    if steady:
        lines.append(f"steady state: {steady['frames']} frames of the {steady.get('scene', 'scene')}, "
                     f"chunks of {steady['chunk']}")
        for name, row in steady["peers"].items():
            if row["status"] != "ok":
                lines.append(f"  {name:<10}{row.get('detail', row['status'])}")
                continue
            r = steady["ratios"].get(name)
            ratio = f"  ours/peer {r['median']:.3f}" if r and r["median"] else ""
            lines.append(f"  {name:<10}median {row['median_ms']:.3f} ms, p99 {row['p99_ms']:.3f}, "
                         f"max {row['max_ms']:.2f}, total {row['total_s']:.2f} s; first/last chunk "
                         f"{row['first_chunk_median_ms']:.3f}/{row['last_chunk_median_ms']:.3f} ms{ratio}")
    if results.get("per_frame"):
        lines += format_per_frame(results["per_frame"])
    if results.get("objects"):
        lines += format_objects(results["objects"])
    if results.get("closed"):
        lines += format_closed(results["closed"])
    if results.get("turntable"):
        lines += format_turntable(results["turntable"])
    starts = results.get("starts")
    if starts:
        lines.append(f"whole-process render of the {starts['scene']}, {starts['reps']} runs each:")
        for name in starts["warm"]:
            cold, warm = starts["cold"].get(name, {}), starts["warm"].get(name, {})
            r = starts["ratios"].get(name, {})
            ratio = ""
            if r:
                ratio = (f"  ours/peer cold {_fmt(r.get('cold', {}).get('median'), 3)}, "
                         f"warm {_fmt(r.get('warm', {}).get('median'), 3)}")
            check = starts["checks"].get(name)
            diff = f", image max diff {check['max_diff']}" if check else ""
            lines.append(f"  {name:<10}cold {_fmt(cold.get('median_ms'), 0)} ms, warm "
                         f"{_fmt(warm.get('median_ms'), 0)} ms (CPU {_fmt(warm.get('cpu_ms'), 0)} ms){diff}{ratio}")
        for name, row in starts["cold"].items():
            if "error" in row:
                lines.append(f"  {name:<10}failed: {row['error']}")
    lines.append("targets:")
    for t in results.get("targets", []):
        verdict = {True: "MET", False: "NOT MET", None: "NOT MEASURED"}[t["met"]]
        lines.append(f"  {t['target']}: goal {t['goal']}, measured {_fmt(t['measured'], 3)} -> {verdict}"
                     + (f" ({t['note']})" if t["note"] else ""))
    if "elapsed_s" in results:
        lines.append(f"run took {results['elapsed_s']:.0f} s")
    return "\n".join(lines)


def plot(results: dict, path: str) -> None:
    """Ladders (ms per frame against triangles and pixels) and the main cases' ratios, one PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    main = {c["name"]: c for c in results["cases"]}.get("phong100k")
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8))
    for ax, group, label in ((axes[0], "triangles", "triangles (1024x1024)"),
                             (axes[1], "pixels", "pixels (100k triangles)")):
        cases = [c for c in results["cases"] if c["group"] == group]
        if main is not None:
            x = main["triangles"] if group == "triangles" else main["width"] * main["height"]
            cases.append({**main, "x": x})
        cases.sort(key=lambda c: c["x"])
        for name in ("ours", *PEER_NAMES):
            pts = [(c["x"], c["peers"][name]["median_ms"]) for c in cases
                   if c["peers"].get(name, {}).get("median_ms") is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), marker="o", label=name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("ms per frame (incl. readback)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    ax = axes[2]
    mains = [c for c in results["cases"] if c["group"] == "main"]
    width = 0.35
    for k, name in enumerate(PEER_NAMES):
        values = [c["ratios"].get(name, {}).get("median") or 0 for c in mains]
        ax.bar(np.arange(len(mains)) + (k - 0.5) * width, values, width, label=f"ours/{name}")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xticks(np.arange(len(mains)), [c["name"] for c in mains], rotation=20)
    ax.set_ylabel("ours / peer (below 1: ours faster)")
    ax.legend()
    fig.suptitle(f"renderer bench --peers, {results['machine']['date']}, {results['machine']['cores']} cores")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)



def format_objects(result: dict) -> list[str]:
    lines = [f"{result['objects']} objects ({result['triangles']:,} triangles, {result['width']}x{result['height']}) "
             f"against the same triangles as one object, CPU ms per frame (all threads), {result['reps']} reps:"]
    for name, row in result["peers"].items():
        if row["status"] != "ok":
            lines.append(f"  {name:<10}{row['status']}: {row.get('detail', '')}")
            continue
        lines.append(f"  {name:<10}many {row['many_cpu_ms']:.1f}, one {row['one_cpu_ms']:.1f}, many/one "
                     f"{row['many_over_one']:.3f}  ({' '.join(f'{x:.2f}' for x in row['per_rep'])})")
    return lines


def format_per_frame(result: dict) -> list[str]:
    lines = [f"the fixed cost of a frame, ms per frame (median of {result['chunks']} chunks of {result['chunk']} "
             "frames, the paths alternating), ours/moderngl chunk by chunk:"]
    for title, row in result["scenes"].items():
        lines.append(f"  {title}:")
        for name, path in row["paths"].items():
            if path["status"] != "ok":
                lines.append(f"    {name:<22}{path['status']}: {path.get('detail', '')}")
                continue
            r = row["ratios"].get(name)
            ratio = f"  ours/moderngl {r['median']:.3f}" if r and r["median"] else ""
            lines.append(f"    {name:<22}{path['median_ms']:.3f} ms{ratio}")
    return lines


def format_closed(result: dict) -> list[str]:
    lines = [f"{result['scene']}, ms per frame, {result['reps']} reps (ratios: ours with auto / the row):"]
    for name, row in result["peers"].items():
        if row["status"] != "ok":
            lines.append(f"  {name:<10}{row['status']}: {row.get('detail', '')}")
            continue
        r = result["ratios"].get(name)
        ratio = f"  CPU {r['cpu']['median']:.3f}, wall {r['wall']['median']:.3f}" if r else ""
        lines.append(f"  {name:<10}CPU {row['cpu_ms']:.1f}, wall {row['wall_ms']:.1f}{ratio}")
    return lines


def format_turntable(result: dict) -> list[str]:
    lines = [f"turntable, whole process: {result['scene']}, {result['reps']} runs each:"]
    for name, row in result["peers"].items():
        if row["status"] != "ok":
            lines.append(f"  {name:<19}{row['status']}: {row.get('detail', '')}")
            continue
        r = result["ratios"].get(name)
        ratio = ""
        if r:
            ratio = f"  ours/peer CPU {r['cpu']['median']:.3f}, wall {r['wall']['median']:.3f}"
        diff = "" if row.get("max_diff") is None else (
            f", max diff {row['max_diff']}, at most {row['most_bad_pixels']} pixel(s) of a frame beyond {TOLERANCE}")
        lines.append(f"  {name:<19}CPU {row['cpu_ms']:.0f} ms, wall {row['wall_ms']:.0f} ms "
                     f"({row['frames_per_s_wall']:.1f} frames/s){diff}{ratio}")
    return lines
