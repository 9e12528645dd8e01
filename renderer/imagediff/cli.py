"""The `renderer diff A B` subcommand: compare two images for CI.

Takes command-line options (see add_parser, and docs/diff.md). Hands on an
exit code — 0 equal within tolerance, 1 different (pixels, size, layout or
frame count: the JSON's `reason` says which), 2 unreadable, damaged or
unsupported input or an unwritable output — a one-line verdict on stdout, and the optional heatmap/JSON/HTML
reports, each written atomically. Errors are one line `error: FILE: message`
on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence

from renderer.errors import InputError
from renderer.imagediff import compare as cmp
from renderer.imagediff import report
from renderer.imagediff.bands import ALPHA_MODES
from renderer.imagediff.io import png_bytes, read_image
from renderer.imagediff.shift import MAX_SHIFT

EXIT_EQUAL = 0
EXIT_DIFFERENT = 1
EXIT_ERROR = 2


def _argtype(parse, what: str):
    def convert(text: str):
        try:
            return parse(text)
        except ValueError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    convert.__name__ = what  # argparse names the type in its error messages
    return convert


def _parse_shift(text: str) -> int:
    if not text.strip().isdigit() or int(text) > MAX_SHIFT:
        raise ValueError(f"shift must be a whole number of pixels from 0 to {MAX_SHIFT}, not {text!r}")
    return int(text)


DESCRIPTION = """\
Compare image B against reference image A (PNG 1-16 bit, or .npy float/uint8/uint16
arrays of shape (H,W), (H,W,1..4)). Differences are in 8-bit levels:
|a-b|*255 on values normalised to [0,1], the same for every input format.
Layouts are compared by value: grey = RGB with equal channels, no alpha = opaque;
colour is weighted by alpha unless --alpha says otherwise. Animated PNGs are compared
frame by frame. A pixel is bad when its largest channel difference exceeds the threshold.
Exit status: 0 equal within tolerance, 1 different (the JSON's reason: pixels, size,
layout or frames), 2 unreadable or damaged input or other error."""


def add_parser(subparsers) -> argparse.ArgumentParser:
    """Add the `diff` subcommand to an argparse subparsers object; returns its parser."""
    p = subparsers.add_parser(
        "diff", help="compare two images (exit 0 equal, 1 different, 2 error)",
        description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("a", metavar="A", help="reference image")
    p.add_argument("b", metavar="B", help="image to check")
    p.add_argument("--threshold", type=_argtype(cmp.parse_levels, "levels"), default=0.0, metavar="LEVELS",
                   help="per-pixel tolerance in levels (default 0: any difference is bad); "
                        "with --metric rmse, the RMSE limit")
    p.add_argument("--max-bad", type=_argtype(cmp.parse_max_bad, "max-bad"), default=cmp.MaxBad(count=0),
                   metavar="N|P%", help="bad pixels allowed: a count or a percentage of compared pixels "
                                        "(default 0)")
    p.add_argument("--fail-above", type=_argtype(cmp.parse_levels, "levels"), default=None, metavar="LEVELS",
                   help="any pixel more than this many levels off fails, whatever --max-bad allows")
    motion = p.add_mutually_exclusive_group()
    motion.add_argument("--shift", type=_argtype(_parse_shift, "pixels"), default=0, metavar="N",
                        help="motion tolerance: a pixel passes if each channel lies within the range (min..max, "
                             "± threshold) of the other image's pixels at most N pixels away, checked both "
                             "ways; absorbs sub-pixel moves (default 0)")
    motion.add_argument("--offset-match", type=_argtype(_parse_shift, "pixels"), default=0, metavar="N",
                        help="strict position deviation: a pixel passes if one pixel of the other image at most "
                             "N pixels away matches it within the threshold on every channel, checked both ways")
    p.add_argument("--alpha", choices=ALPHA_MODES, default="premultiplied",
                   help="premultiplied: compare colour weighted by alpha, plus alpha, so the colour of a fully "
                        "transparent pixel never counts (default); straight: stored colour and alpha as they "
                        "are; ignore: colour only")
    p.add_argument("--mask", metavar="MASK", help="image (PNG or .npy) whose nonzero pixels get "
                                                   "--mask-threshold instead of --threshold")
    p.add_argument("--mask-threshold", type=_argtype(cmp.parse_levels, "levels"), default=255.0,
                   metavar="LEVELS", help="tolerance inside the mask (default 255: masked pixels of "
                                          "[0,1] images never count as bad)")
    p.add_argument("--ignore", type=_argtype(cmp.parse_rect, "rectangle"), action="append", default=[],
                   metavar="X,Y,W,H", help="exclude a rectangle entirely (repeatable)")
    p.add_argument("--metric", choices=cmp.METRICS, default="abs",
                   help="abs: largest channel difference per pixel (default); rmse: whole-image RMSE "
                        "<= threshold; flip: NVIDIA FLIP per pixel, x255 (needs renderer[flip])")
    p.add_argument("--heatmap", metavar="OUT.png", help="write a PNG showing where and how much")
    p.add_argument("--json", metavar="OUT.json", help="write the statistics as JSON")
    p.add_argument("--html", metavar="OUT.html", help="write a self-contained HTML report")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on stdout")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    """Run a parsed `diff` command; returns the exit code and never raises for bad input."""
    try:
        return _run(args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_ERROR
    except Exception as exc:
        # Exit 1 means "different" here, so even our own bugs must exit 2.
        if os.environ.get("RENDERER_DEBUG"):
            raise
        print(f"error: internal failure ({type(exc).__name__}: {exc}); "
              "rerun with RENDERER_DEBUG=1 for a traceback", file=sys.stderr)
        return EXIT_ERROR


def _run(args: argparse.Namespace) -> int:
    a, b = _read_pair(args.a, args.b)
    mask = None
    if args.mask:
        mask = cmp.mask_from_image(read_image(args.mask))
    shift, shift_mode = (args.offset_match, "offset") if args.offset_match else (args.shift, "range")
    options = cmp.DiffOptions(threshold=args.threshold, max_bad=args.max_bad,
                              mask_threshold=args.mask_threshold, metric=args.metric,
                              ignore=tuple(args.ignore), fail_above=args.fail_above, shift=shift,
                              shift_mode=shift_mode, alpha=args.alpha)
    result = cmp.compare(a, b, options, mask=mask, mask_source=args.mask, processes=True)

    data = report.result_dict(result, a, b, mask_file=args.mask)
    # An animation's heatmap and crops are of the frame its figures are (the first unequal one).
    shown_a, shown_b = (a.frame(result.frame), b.frame(result.frame)) if result.frames > 1 else (a, b)
    heat = report.heatmap(shown_a, result) if (args.heatmap or args.html) else None
    # Render everything before writing anything, so a late failure cannot leave a partial set.
    outputs: list[tuple[str, bytes]] = []
    notes: list[str] = []
    if args.heatmap:
        if heat is None:
            notes.append(f"note: {args.heatmap} not written: {result.reason}")
        else:
            outputs.append((args.heatmap, png_bytes(heat)))
    if args.json:
        outputs.append((args.json, report.json_text(data).encode("utf-8")))
    if args.html:
        outputs.append((args.html, report.html_page(data, shown_a, shown_b, heat, result=result).encode("utf-8")))
    _write_all(outputs)

    if not getattr(args, "quiet", False):
        print(f"{result.summary()}  [{a.source} vs {b.source}]")
    for note in notes:
        print(note, file=sys.stderr)
    return EXIT_EQUAL if result.equal else EXIT_DIFFERENT


def _write_all(outputs: list[tuple[str, bytes]]) -> None:
    """Every output or none: each is written to its temporary beside it first, and only when all of them are
    written are they renamed into place; a folder that takes no file leaves every destination as it was."""
    import contextlib

    from renderer.atomic import atomic_path, write_synced

    with contextlib.ExitStack() as stack:
        for path, blob in outputs:
            try:
                write_synced(stack.enter_context(atomic_path(path)), blob)
            except OSError as exc:
                raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None


def _read_pair(path_a: str, path_b: str):
    """Decode A and B on two threads (zlib and Pillow's decoder release the GIL): on a big pair
    decoding is most of the time. A's error is reported first, as if read in order."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as pool:
        fa, fb = pool.submit(read_image, path_a), pool.submit(read_image, path_b)
        return fa.result(), fb.result()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="renderer")
    sub = parser.add_subparsers(dest="command", required=True)
    add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Stand-alone entry: `main(["diff", "a.png", "b.png", ...])`; the leading "diff" is optional."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] != "diff":
        argv.insert(0, "diff")
    args = build_parser().parse_args(argv)
    return run(args)


if __name__ == "__main__":
    raise SystemExit(main())
