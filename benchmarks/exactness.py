"""The exactness campaign: N generated scenes through `renderer batch --compare`. Prints figures, asserts nothing.

Scenes number S .. S+N-1 of tests/scenegen.py (random valid scenes over the whole scene format) are
written into a work folder with a SPEC of one job each, and run by `renderer batch --compare` on a
Dask LocalCluster (or the cluster at --scheduler) on the lavapipe --driver names. From batch.json it
prints, per stage (vertex, coverage, depth, varyings, color), the share of scenes the stage judges
equivalent (no unknown element) and exact (no differing element), the scenes and elements with
mismatches and unknowns; then every failing scene (not equivalent, or a failed job) with its stages.
Each failing scene is kept as DIR/seed-S.toml (written for that folder, its seed and figures in the
header comment), ready for tests/data/exactness/.

`--minimize SCENE.toml` instead shrinks one failing scene in this process: objects, lights, materials,
transform steps and optional keys are dropped and the image halved for as long as the first stage with
unknown elements stays the same; the result is written beside it as SCENE.min.toml.

With --textured the scenes are scenegen.generate_textured's: the same seeds' scenes with textures added;
with --mipmapped scenegen.generate_mipmapped's: the textured ones with mipmaps on most textures; with
--transparent scenegen.generate_transparent's: the textured ones in rgba8 with transparent materials.

Run: .venv/bin/python benchmarks/exactness.py --count 300 --seed 0 --driver mesa-25.0 [--out DIR]
     [--scheduler tcp://HOST:8786] [--workers N] [--validation] [--textured | --mipmapped | --transparent]
     .venv/bin/python benchmarks/exactness.py --minimize DIR/seed-000012.toml [--driver mesa-25.0]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

STAGES = ("vertex", "coverage", "depth", "varyings", "color")


def scene_name(seed: int) -> str:
    return f"seed-{seed:06d}"


GENERATOR = "generate"  # or "generate_textured" (--textured), "generate_mipmapped" (--mipmapped),
# "generate_transparent" (--transparent): the scenegen entry point the campaign runs


def generate(seed: int, folder: Path) -> str:
    import scenegen

    return getattr(scenegen, GENERATOR)(seed, folder)


def write_campaign(work: Path, seeds) -> Path:
    """One scene file per seed in `work` and the SPEC that runs them; returns the SPEC's path."""
    jobs = []
    for seed in seeds:
        (work / f"{scene_name(seed)}.toml").write_text(generate(seed, work), encoding="utf-8")
        jobs.append(f'[[jobs]]\nscene = "{scene_name(seed)}.toml"\n')
    spec = work / "spec.toml"
    spec.write_text("\n".join(jobs), encoding="utf-8")
    return spec


def stage_rows(record: dict) -> dict:
    """stage -> (elements, mismatches, unknown) of one job's compare record."""
    rows = {}
    for stage in STAGES:
        s = record.get("compare", {}).get("stages", {}).get(stage, {})
        unknown = s.get("causes", {}).get("unknown", {}).get("elements", 0)
        rows[stage] = (s.get("elements", 0), s.get("mismatches", 0), unknown)
    return rows


def describe(record: dict) -> str:
    if record.get("status") != "ok":
        return record.get("error") or "failed"
    parts = [f"{stage} {m} mismatches ({u} unknown, of {e})" for stage, (e, m, u) in stage_rows(record).items() if m]
    written = record.get("compare", {}).get("written_image_pixels_differ", 0)
    if written:
        parts.append(f"the written image differs from the judged capture frame at {written} pixels")
    return "; ".join(parts) or "equivalent"


def keep(out: Path, seed: int, record: dict, driver: str):
    """The failing scene, generated again for `out` (its paths relative to it), with what failed."""
    header = [f"# tests/scenegen.py {GENERATOR} seed {seed}, driver {driver}: "
              f"{'NOT equivalent' if record.get('status') == 'ok' else 'job failed'}",
              f"# {describe(record)}"]
    (out / f"{scene_name(seed)}.toml").write_text("\n".join(header) + "\n" + generate(seed, out), encoding="utf-8")


def first_unknown_stage(comparison) -> str | None:
    return next((name for name, stage in comparison.stages.items() if stage.count("unknown")), None)


def _candidates(doc: dict):
    """Smaller versions of `doc`, one edit each, the largest cuts first."""
    import copy

    def edited(fn):
        new = copy.deepcopy(doc)
        fn(new)
        return new

    objects = doc.get("objects", [])
    for i in range(len(objects)):
        if len(objects) > 1:
            yield edited(lambda d, i=i: d["objects"].pop(i))
    for key in ("lights", "materials"):
        if doc.get(key):
            yield edited(lambda d, key=key: d.pop(key))
            for i in range(len(doc[key])):
                yield edited(lambda d, key=key, i=i: d[key].pop(i))
    out = doc["output"]
    for axis in ("width", "height"):
        if out[axis] > 1:
            yield edited(lambda d, axis=axis: d["output"].__setitem__(axis, (d["output"][axis] + 1) // 2))
    for section in ("output", "camera", "render", "shaders"):
        for key in list(doc.get(section, {})):
            if (section, key) not in {("output", "width"), ("output", "height"), ("camera", "projection")}:
                yield edited(lambda d, section=section, key=key: d[section].pop(key))
    for i, obj in enumerate(objects):
        for j in range(len(obj.get("transform", []))):
            yield edited(lambda d, i=i, j=j: d["objects"][i]["transform"].pop(j))
        for key in obj:
            if key not in ("mesh", "vertices"):
                yield edited(lambda d, i=i, key=key: d["objects"][i].pop(key))
    for i, light in enumerate(doc.get("lights", [])):
        for key in ("color", "intensity", "attenuation"):
            if key in light:
                yield edited(lambda d, i=i, key=key: d["lights"][i].pop(key))


def minimize(path: Path) -> Path:
    """Shrink the failing scene at `path` while its first stage with unknown elements stays; write SCENE.min.toml."""
    import tomllib

    from fuzzing import dumps

    from renderer.equivalence import compare_scene
    from renderer.errors import InputError
    from renderer.scene import parse_scene
    from renderer.vulkan import VulkanRenderer

    doc = tomllib.loads(path.read_text(encoding="utf-8"))
    renderer = VulkanRenderer()

    def stage_of(candidate: dict):
        try:
            scene = parse_scene(dumps(candidate), str(path), base_dir=path.parent)
            return first_unknown_stage(compare_scene(scene, renderer))
        except InputError:
            return None

    target = stage_of(doc)
    if target is None:
        raise SystemExit(f"{path}: equivalent (or invalid) here: nothing to minimize")
    tries, changed = 0, True
    while changed:
        changed = False
        for candidate in _candidates(doc):
            tries += 1
            if stage_of(candidate) == target:
                doc, changed = candidate, True
                break
    renderer.close()
    result = path.with_suffix(".min.toml")
    result.write_text(f"# minimized from {path.name} ({tries} tries): {target} stays unknown\n" + dumps(doc),
                      encoding="utf-8")
    print(f"{result}: {target}, {len(doc.get('objects', []))} object(s), {len(doc.get('lights', []))} light(s), "
          f"{doc['output']['width']}x{doc['output']['height']} ({tries} tries)")
    return result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0, help="the first scene's seed")
    parser.add_argument("--driver", default="system", help="system, mesa-25.0 or an ICD json (as renderer --driver)")
    parser.add_argument("--out", help="folder for the failing scenes (default: a new temporary folder)")
    parser.add_argument("--scheduler", help="an existing Dask cluster (default: a local one)")
    parser.add_argument("--workers", type=int, help="worker processes of the local cluster")
    parser.add_argument("--validation", action="store_true", help="the workers render with the validation layer")
    parser.add_argument("--minimize", metavar="SCENE.toml", help="shrink this failing scene instead (in process)")
    parser.add_argument("--textured", action="store_true",
                        help="textured scenes (scenegen.generate_textured) instead of scenegen.generate's")
    parser.add_argument("--mipmapped", action="store_true",
                        help="textured scenes with mipmaps (scenegen.generate_mipmapped)")
    parser.add_argument("--transparent", action="store_true",
                        help="transparent scenes (scenegen.generate_transparent) instead of scenegen.generate's")
    args = parser.parse_args(argv)
    global GENERATOR
    GENERATOR = ("generate_transparent" if args.transparent else "generate_mipmapped" if args.mipmapped
                 else "generate_textured" if args.textured else "generate")
    if args.minimize:
        from renderer import drivers

        drivers.select(args.driver)
        minimize(Path(args.minimize))
        return 0

    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="exactness-"))
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(args.seed, args.seed + args.count)
    with tempfile.TemporaryDirectory(prefix="exactness-work-") as tmp:
        work = Path(tmp)
        spec = write_campaign(work, seeds)
        command = [sys.executable, "-m", "renderer", "batch", str(spec), "-o", str(work / "batch"), "--compare",
                   "--driver", args.driver]
        if args.scheduler:
            command += ["--scheduler", args.scheduler]
        if args.workers:
            command += ["--workers", str(args.workers)]
        if args.validation:
            command.append("--validation")
        t0 = time.perf_counter()
        load0 = os.getloadavg()[0]
        proc = subprocess.run(command, capture_output=True, text=True)
        seconds = time.perf_counter() - t0
        if proc.returncode not in (0, 1):
            print(proc.stderr.strip(), file=sys.stderr)
            return proc.returncode
        batch = json.loads((work / "batch" / "batch.json").read_text())

    records = {int(r["id"].split("-")[1]): r for r in batch["jobs"]}
    summary = batch["summary"]
    environments = summary.get("environments") or {}
    mesa = sorted({str(e.get("mesa_version", "?")) for e in environments.values()}) or ["?"]
    ok = [r for r in records.values() if r.get("status") == "ok"]
    equivalent = [r for r in ok if r.get("equivalent")]
    kind = ("transparent scenes" if args.transparent else "mipmapped scenes" if args.mipmapped
            else "textured scenes" if args.textured else "scenes")
    print(f"exactness: {len(records)} {kind} (seeds {args.seed}-{args.seed + args.count - 1}), driver {args.driver} "
          f"(Mesa {', '.join(mesa)}), {seconds:.0f} s ({seconds / max(len(records), 1):.2f} s per scene, "
          f"load average {load0:.1f} -> {os.getloadavg()[0]:.1f})")
    print(f"  equivalent: {len(equivalent)} of {len(records)} ({100 * len(equivalent) / max(len(records), 1):.1f}%); "
          f"jobs failed: {len(records) - len(ok)}")
    print(f"  {'stage':<9} {'equivalent':>11} {'exact':>8} {'scenes w/ mismatches':>21} {'mismatches':>11} "
          f"{'unknown':>9} {'elements':>12}")
    for stage in STAGES:
        rows = [stage_rows(r)[stage] for r in ok]
        judged = len(rows)
        eq = sum(1 for _, _, u in rows if u == 0)
        exact = sum(1 for _, m, _ in rows if m == 0)
        print(f"  {stage:<9} {100 * eq / max(judged, 1):>10.1f}% {100 * exact / max(judged, 1):>7.1f}% "
              f"{judged - exact:>21} {sum(m for _, m, _ in rows):>11} {sum(u for _, _, u in rows):>9} "
              f"{sum(e for e, _, _ in rows):>12}")
    failing = {seed: r for seed, r in sorted(records.items()) if r.get("status") != "ok" or not r.get("equivalent")}
    for seed, record in failing.items():
        keep(out, seed, record, args.driver)
        print(f"  seed {seed}: {describe(record)}")
    print(f"  {len(failing)} failing scene(s) kept in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
