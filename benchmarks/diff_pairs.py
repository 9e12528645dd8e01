"""The pairs a CI engineer diffs, made anew and judged by `renderer diff` (figures only): docs/diff.md's table.

    PYTHONPATH=. .venv/bin/python benchmarks/diff_pairs.py [--keep DIR] [--big]

Renders shipped scenes with lavapipe and makes each pair from them: PNG rewrites (pngcrush -blacken, when
pngcrush is installed; else the same rewrite in numpy, said in the row), premultiplied colour stored as
straight alpha, animated PNGs, damaged files, sub-pixel camera moves (eye and target moved sideways by a
fraction of a pixel at the target's depth) on smooth, specular and flat scenes at 1 and 4 samples, and
regressions of a few levels (material, light, geometry). Each row prints what `renderer diff` said (exit
code, JSON reason, bad pixels), ImageMagick's `compare -metric AE` beside it when installed, the verdict
CI wants and whether it was given. `--big` adds the 4096x4096 spot pairs (6 isolated bad pixels, 26 spots).
Exit status 1 when a row did not get its verdict.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import shutil
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np
from PIL import Image as PILImage

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from renderer.imagediff import cli  # noqa: E402

ROWS: list[tuple[str, str, str, str, bool]] = []


def diff(a: Path, b: Path, *options: str) -> tuple[int, dict | None, str]:
    """(exit code, JSON report or None, stderr) of `renderer diff A B OPTIONS` run in this process."""
    report = a.parent / "report.json"
    report.unlink(missing_ok=True)
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
        rc = cli.main(["diff", str(a), str(b), "--json", str(report), *options])
    data = json.loads(report.read_text()) if report.exists() else None
    return rc, data, err.getvalue().strip()


def magick_ae(a: Path, b: Path) -> str:
    tool = shutil.which("compare")
    if tool is None:
        return "(not installed)"
    out = subprocess.run([tool, "-metric", "AE", str(a), str(b), "null:"], capture_output=True, text=True)
    if out.returncode == 2:
        return "refuses"
    return out.stderr.split()[0] if out.stderr else "?"


def said(rc: int, data: dict | None, err: str) -> str:
    if rc == 2:
        return "exit 2: " + err.split(": ", 2)[-1][:70]
    text = f"exit {rc}"
    if data is not None:
        text += f", {data['bad_pixels']:,} bad" + (f" ({data['reason']})" if data["reason"] else "")
    return text


def row(pair: str, options: str, result: tuple[int, dict | None, str], others: str, wanted: str, ok: bool):
    ROWS.append((pair, options, said(*result), others, wanted + (" ✓" if ok else " ✗ NOT MET")))
    print(f"| {pair} | `{options}` | {said(*result)} | {others} | {wanted}{' ✓' if ok else ' ✗ NOT MET'} |",
          flush=True)


class Renders:
    def __init__(self, folder: Path):
        from renderer.api import Session

        self.folder = folder
        self.session = Session("vulkan")

    def png(self, name: str, scene: str, overrides: dict | None = None) -> Path:
        from renderer.imagediff.io import png_bytes
        from renderer.scene import load_scene

        image, _ = self.session.render_details(load_scene(ROOT / "scenes" / scene, overrides or {}, {}, []))
        path = self.folder / f"{name}.png"
        path.write_bytes(png_bytes(np.asarray(image)))
        return path


def camera_move(scene: str, pixels: float, axis: str, extra: dict) -> dict:
    """Overrides moving eye and target together by `pixels` at the target's depth, along x or y of the view."""
    doc = tomllib.loads((ROOT / "scenes" / scene).read_text())
    cam, height = doc["camera"], extra.get("output.height", doc["output"]["height"])
    eye, target = np.array(cam["eye"], float), np.array(cam["target"], float)
    forward = (target - eye) / np.linalg.norm(target - eye)
    right = np.cross(forward, [0.0, 1.0, 0.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    if cam["projection"] == "orthographic":
        view = cam["top"] - cam["bottom"]
    else:
        view = 2 * np.linalg.norm(target - eye) * math.tan(math.radians(cam["fov_y"]) / 2)
    offset = (right if axis == "x" else up) * pixels * view / height
    return extra | {"camera.eye": (eye + offset).tolist(), "camera.target": (target + offset).tolist()}


def alpha_rows(r: Renders, folder: Path) -> None:
    clear = {"output.background": [0.05, 0.05, 0.08, 0.0]}
    a = r.png("clear", "shading_models.toml", clear)
    arr = np.asarray(PILImage.open(a)).copy()
    # Colour under alpha 0 that a renderer might leave there: what -blacken then zeroes.
    noisy = arr.copy()
    zero = noisy[..., 3] == 0
    noisy[zero, :3] = np.random.default_rng(1).integers(0, 256, (int(zero.sum()), 3), dtype=np.uint8)
    src = folder / "noisy.png"
    PILImage.fromarray(noisy).save(src)
    black = folder / "blackened.png"
    if shutil.which("pngcrush"):
        subprocess.run(["pngcrush", "-q", "-blacken", str(src), str(black)], check=True, capture_output=True)
        how = "pngcrush -blacken"
    else:
        out = noisy.copy()
        out[zero, :3] = 0
        PILImage.fromarray(out).save(black)
        how = "colour under alpha 0 zeroed (pngcrush not installed)"
    res = diff(src, black)
    straight = diff(src, black, "--alpha", "straight")
    row(f"{how}, shading_models over a transparent background", "", res,
        f"IM {magick_ae(src, black)}; `--alpha straight`: {straight[1]['bad_pixels']:,} bad",
        "equal", res[0] == 0)
    bug = arr.copy()
    bug[..., :3] = np.rint(arr[..., :3] * (arr[..., 3:] / 255.0)).astype(np.uint8)
    buggy = folder / "premultiplied_as_straight.png"
    PILImage.fromarray(bug).save(buggy)
    res = diff(a, buggy, "--threshold", "2")
    straight = diff(a, buggy, "--threshold", "2", "--alpha", "straight")
    translucent = int(((arr[..., 3] > 0) & (arr[..., 3] < 255)).sum())
    row("premultiplied colour stored as straight alpha (same render)", "--threshold 2", res,
        f"IM {magick_ae(a, buggy)}; {translucent:,} translucent pixels; straight {straight[1]['bad_pixels']:,}",
        "different, counting only visible pixels", res[0] == 1 and res[1]["bad_pixels"] <= translucent)


def frame_rows(r: Renders, folder: Path) -> None:
    frames = [np.asarray(PILImage.open(r.png(f"orbit{i}", "cubes_perspective.toml",
                                             {"camera.eye": [5 - i, 4, 6 + i]}))) for i in range(3)]

    def apng(name, arrays):
        path = folder / name
        ims = [PILImage.fromarray(x) for x in arrays]
        ims[0].save(path, save_all=True, append_images=ims[1:], duration=100)
        return path

    anim = apng("anim.png", frames)
    first = folder / "first.png"
    PILImage.fromarray(frames[0]).save(first)
    res = diff(anim, first)
    row("APNG (3 frames of a camera path) vs its first frame", "", res, "", "different: frames",
        res[0] == 1 and res[1]["reason"] == "frames")
    changed = [f.copy() for f in frames]
    changed[1][100:104, 150:154, :3] = 255
    other = apng("anim2.png", changed)
    res = diff(anim, other)
    row("two APNGs differing in frame 2 (a 4x4 white patch)", "", res,
        f"frames' bad pixels {res[1]['frames']['bad_pixels']}", "different: pixels in frame 2",
        res[0] == 1 and res[1]["frames"]["reported"] == 1)


def damage_rows(folder: Path) -> None:
    good = folder / "orbit0.png"
    data = good.read_bytes()
    pos = data.index(b"IDAT") - 4
    (length,) = __import__("struct").unpack(">I", data[pos:pos + 4])
    crc = bytearray(data)
    crc[pos + 8 + length + 3] ^= 0x01
    cases = {"a corrupt IDAT CRC": bytes(crc), "a missing IEND": data[:-12], "trailing garbage": data + b"\0" * 9}
    for what, blob in cases.items():
        bad = folder / f"damaged_{len(what)}.png"
        bad.write_bytes(blob)
        res = diff(good, bad)
        row(f"a PNG with {what}", "", res, f"IM {magick_ae(good, bad)}", "exit 2", res[0] == 2)


MOVES = (("shading_models.toml", "smooth + specular spheres"), ("shininess_sweep.toml", "specular sweep"),
         ("cubes_perspective.toml", "flat cubes"), ("point_lights.toml", "point lights"),
         ("teapot.toml", "teapot (mesh with gaps)"), ("bunny.toml", "bunny (fine detail)"))


# Fractions of a pixel at the target's depth, both signs, both axes.
MOVE_STEPS = ((0.27, "x"), (0.38, "y"), (-0.45, "x"), (-0.19, "y"))


def motion_rows(r: Renders) -> None:
    for scene, what in MOVES:
        for samples in (1, 4):
            base = {"output.samples": samples}
            a = r.png(f"m_{scene}_{samples}_a", scene, base)
            for pixels, axis in MOVE_STEPS:
                b = r.png(f"m_{scene}_{samples}_b", scene, camera_move(scene, pixels, axis, base))
                res = diff(a, b, "--threshold", "2", "--shift", "1")
                offset = diff(a, b, "--threshold", "2", "--offset-match", "1")
                wider = diff(a, b, "--threshold", "2", "--shift", "2")
                row(f"{what}, {samples}x, camera {pixels} px along {axis}", "--threshold 2 --shift 1", res,
                    f"no shift {res[1]['unshifted_bad_pixels']:,}; `--offset-match 1` {offset[1]['bad_pixels']:,}; "
                    f"`--shift 2` {wider[1]['bad_pixels']:,}", "equal", res[0] == 0)


REGRESSIONS = (
    ("shading_models.toml", "material: diffuse x0.98 (spheres)", {"materials.0.diffuse": [0.196, 0.343, 0.784]}),
    ("teapot.toml", "material: diffuse x0.98 (teapot)", {"materials.0.diffuse": [0.833, 0.804, 0.735]}),
    ("teapot.toml", "light: intensity 0.9 -> 0.88", {"lights.0.intensity": 0.88}),
    ("shininess_sweep.toml", "material: shininess 64 -> 60", {"materials.3.shininess": 60}),
    ("shading_models.toml", "geometry: Gouraud sphere at 11 subdivisions, not 10", {"objects.2.subdivisions": 11}),
    ("shininess_sweep.toml", "geometry: one sphere at 28 subdivisions, not 32", {"objects.3.subdivisions": 28}),
    ("teapot.toml", "geometry: teapot rotated 0.5 degrees",
     {"objects.0.transform": [{"rotate": {"axis": [0, 1, 0], "degrees": -30.5}}]}),
)


def regression_rows(r: Renders) -> None:
    for scene, what, change in REGRESSIONS:
        for samples in (1, 4):
            a = r.png("reg_a", scene, {"output.samples": samples})
            b = r.png("reg_b", scene, {"output.samples": samples} | change)
            res = diff(a, b, "--threshold", "2", "--shift", "1")
            wider = diff(a, b, "--threshold", "2", "--shift", "2")
            direct = np.abs(np.asarray(PILImage.open(a), int) - np.asarray(PILImage.open(b), int)).max()
            row(f"{what}, {samples}x", "--threshold 2 --shift 1", res,
                f"largest change {direct} levels; `--shift 2` {wider[1]['bad_pixels']:,}", "different", res[0] == 1)


def spot_rows(folder: Path) -> None:
    size = 4096
    y, x = np.mgrid[0:size, 0:size].astype(np.float32) / size
    a = np.dstack([x * 255, y * 255, (x + y) * 127, np.full_like(x, 255)]).astype(np.uint8)
    pa = folder / "big_a.png"
    PILImage.fromarray(a).save(pa)
    rng = np.random.default_rng(4)
    for count, radius in ((6, 0), (26, 3)):
        b = a.copy()
        centres = rng.choice(np.arange(1, size // 200) * 200, (count, 2))  # at least 200 pixels apart
        while len({tuple(c) for c in centres}) < count:
            centres = rng.choice(np.arange(1, size // 200) * 200, (count, 2))
        for cy, cx in centres:
            b[cy - radius:cy + radius + 1, cx - radius:cx + radius + 1, 0] ^= 0x80
        pb = folder / f"big_b{count}.png"
        PILImage.fromarray(b).save(pb)
        html = folder / f"big{count}.html"
        res = diff(pa, pb, "--html", str(html))
        page = html.read_text()
        crops = page.count('class="crop"')
        spots = res[1]["spots"]
        listed = len(spots)
        more = f"and {listed - crops} more spots" in page if listed > crops else True
        # Every planted blemish lies in a listed spot (one on a tile border is split between tiles).
        found = all(any(s["x"] <= cx + radius and cx - radius < s["x"] + s["w"] and s["y"] <= cy + radius
                        and cy - radius < s["y"] + s["h"] for s in spots) for cy, cx in centres)
        whole = sum(s["bad_pixels"] for s in spots) == res[1]["bad_pixels"]
        row(f"{count} {'isolated bad pixels' if radius == 0 else '7x7 spots'} at 4096²", "--html", res,
            f"{listed} tiles with bad pixels in the JSON, {crops} crops"
            + (f" + {listed - crops} listed" if listed > crops else ""), "every spot findable",
            found and whole and more and crops == min(listed, 24))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", metavar="DIR", help="keep the pairs in DIR")
    ap.add_argument("--big", action="store_true", help="also the 4096x4096 spot pairs (slow)")
    args = ap.parse_args()
    folder = Path(args.keep or tempfile.mkdtemp(prefix="diff_pairs_"))
    folder.mkdir(parents=True, exist_ok=True)
    print("| pair | options | renderer diff | beside it | wanted |\n|---|---|---|---|---|")
    try:
        r = Renders(folder)
        alpha_rows(r, folder)
        frame_rows(r, folder)
        damage_rows(folder)
        motion_rows(r)
        regression_rows(r)
        if args.big:
            spot_rows(folder)
    finally:
        if not args.keep:
            shutil.rmtree(folder, ignore_errors=True)
    missed = [row for row in ROWS if "NOT MET" in row[4]]
    print(f"\n{len(ROWS) - len(missed)} of {len(ROWS)} rows got their verdict")
    return 1 if missed else 0


if __name__ == "__main__":
    raise SystemExit(main())
