"""Rule sets: where lavapipe generations rasterize differently, and which generation the reference follows.

Takes a device's driver version (the "Mesa X.Y.Z" of VkPhysicalDeviceDriverProperties.driverInfo, or
renderer.environment.environment()'s mesa_version); hands on a `RuleSet`, the switches that the stages
(clip.py, rasterize.py, interpolate.py) read through `active()`. Only rules where the generations
were measured to differ are switches; everything else is common to all of them (see docs/drivers.md for
each difference, how it was measured and the Mesa source that causes it).

Selection: `for_version("25.0.7")` picks the rule set of the device's Mesa major.minor; `for_device` also
takes a rule set that `renderer calibrate` found for that very driver (renderer/calibration). A series
that was neither measured nor calibrated (23.x, 24.x, 25.1, ...) is refused (`UnknownGeneration`, an
InputError: one line, exit 2), never guessed: Mesa changed these rules between 22.3 and 26.1 at versions
not measured here.
`using(rules)` makes a rule set active for a block (a context variable: threads and async tasks each
see their own); without one the reference follows RENDERER_REFERENCE_RULES (a rule set's name) if
set, else the default, Debian 12's own 22.3: a reference render alone has no device to ask.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import re
from dataclasses import dataclass, fields
from pathlib import Path

from renderer.errors import InputError
from renderer.scene.variant import linear_path_format


@dataclass(frozen=True)
class RuleSet:
    name: str
    series: tuple[int, int]  # the Mesa major.minor measured; any other is refused, never guessed
    measured: str  # the exact build the rules were measured on
    # Lines are clipped against the x/y planes of the view volume (22.3). From 23.x lavapipe sets
    # point_line_tri_clip, so draw_pipe_clip.c's clip_line_guard_xy clips lines in z only and the
    # rasterizer's scissor (the framebuffer) cuts them: their rectangle reaches past the frame edge.
    line_clip_xy: bool
    # util_iround, which snaps line ends, line offsets and points: 22.3 rounds half away from zero
    # ((int)(f + 0.5f)); 23+ is lrintf (src/util/u_math.h), half to even like the triangles' cvtps.
    iround_half_even: bool
    # llvmpipe's "linear" mode (lp_state_derived.c check_linear_rasterizer: one single-sample 2D color
    # attachment in a format it lists, no depth/stencil attachment, one viewport) gives triangles the
    # guard band: draw clips them in z only and the framebuffer scissor does the rest. 22.3 lists only
    # B8G8R8A8/X8 (never used here); 25.0 adds R8G8B8A8/X8_UNORM, so a plain rgba8 1x frame without
    # depth test is not clipped in x/y there. The renderer keeps every frame off that path (a frame
    # without depth test gets a depth attachment it does not test against, renderer/vulkan/backend.py):
    # the linear path also rounds some colours otherwise, and compare's capture variant, whose extra
    # attachments keep it off the path, could not judge them. The rule is still measured, on frames drawn
    # without that attachment (`using(..., linear_path=True)`: renderer calibrate's probes, the rule tests).
    linear_rgba8: bool
    # GLSL dot (and so length, distance, normalize, reflect, the lighting): 22.3 and 25.0 sum the
    # products first component first, ((x + y) + z) + w; 26.1 last component first, x + (y + (z + w))
    # (measured on 3,000 random vec2/vec3/vec4 arguments, every one bit-identical; reference/shaders.py dot).
    dot_last_first: bool = False
    # Multisampled lines: 22.3 and 25.0 build the interpolation planes with the 1x pixel offset of 0.5, so
    # at 4x varyings and depth are read half a pixel right and down (interpolate.setup_lines); 26.1 does not.
    msaa_line_plane_slip: bool = True
    # Centroid varyings (multisampling): the numerator is read at the centroid and multiplied by
    # 1 / (1/w) read at the pixel centre (lp_bld_interp.c attribs_update_simple: the position's w there),
    # on 22.3 and 25.0 (interpolate.at_centroids); 26.1 reads that w at the centroid too.
    centroid_w_at_center: bool = True
    # Set on a rule set that `renderer calibrate` found for a generation that was not measured: what it
    # was calibrated from (shown in compare's first line and report). Not a switch.
    calibrated: str = ""


MESA_22_3 = RuleSet("mesa-22.3", (22, 3), "Mesa 22.3.6 (Debian 12)", line_clip_xy=True,
                    iround_half_even=False, linear_rgba8=False)
MESA_25_0 = RuleSet("mesa-25.0", (25, 0), "Mesa 25.0.7 (Debian 12 backports)",
                    line_clip_xy=False, iround_half_even=True, linear_rgba8=True)
MESA_26_1 = RuleSet("mesa-26.1", (26, 1), "Mesa 26.1.6 (Debian 13 backports)",
                    line_clip_xy=False, iround_half_even=True, linear_rgba8=True, dot_last_first=True,
                    msaa_line_plane_slip=False, centroid_w_at_center=False)
RULE_SETS = (MESA_22_3, MESA_25_0, MESA_26_1)
DEFAULT = MESA_22_3

_active: contextvars.ContextVar[RuleSet | None] = contextvars.ContextVar("reference_rules", default=None)
# True while the reference stands in for a Vulkan frame drawn with its one color attachment alone
# (VulkanRenderer.render(..., linear_path=True)), which llvmpipe may draw on its linear path. The
# renderer's own frames never are.
_linear_path: contextvars.ContextVar[bool] = contextvars.ContextVar("reference_linear_path", default=False)


class UnknownGeneration(InputError):
    pass


def parse_version(text: str) -> tuple[int, int, int] | None:
    m = re.search(r"(\d+)\.(\d+)(?:\.(\d+))?", text or "")
    return (int(m.group(1)), int(m.group(2)), int(m.group(3) or 0)) if m else None


def by_name(name: str) -> RuleSet:
    for rules in measured_rule_sets():
        if rules.name == name:
            return rules
    raise UnknownGeneration(f"no reference rule set named '{name}' (known: "
                            f"{', '.join(r.name for r in RULE_SETS)})", file="command line")


def measured_rule_sets() -> tuple[RuleSet, ...]:
    """The measured generations, less those RENDERER_RULES_UNMEASURED names (comma-separated): a way to
    treat a measured driver as a new one, to check what `renderer calibrate` finds on it."""
    hidden = {name.strip() for name in os.environ.get("RENDERER_RULES_UNMEASURED", "").split(",") if name.strip()}
    return tuple(r for r in RULE_SETS if r.name not in hidden)


def _measured(version: str) -> RuleSet | None:
    parsed = parse_version(version)
    if parsed is not None:
        for rules in measured_rule_sets():
            if rules.series == parsed[:2]:
                return rules
    return None


def _refusal(version: str) -> UnknownGeneration:
    known = ", ".join(f"{r.name} (Mesa {r.series[0]}.{r.series[1]}.x)" for r in measured_rule_sets())
    return UnknownGeneration(f"the reference has no rasterization rules for lavapipe Mesa {version or '?'} "
                             f"(it has {known}): run `renderer calibrate` on this driver, or measure that "
                             "generation, before trusting a comparison", file="command line")


def for_version(version: str) -> RuleSet:
    """The rule set of Mesa `version` ("25.0.7", "Mesa 22.3.6 (LLVM 15.0.6)"); refuses an unknown one."""
    found = _measured(version)
    if found is None:
        raise _refusal(version)
    return found


def for_device(device_info: dict) -> RuleSet:
    """The rule set of a Vulkan context's device_info() (or an environment() record): the measured one of its
    generation, else the one `renderer calibrate` recorded for this very driver; refuses otherwise."""
    version = device_info.get("mesa_version") or device_info.get("driver_info", "")
    found = _measured(version) or calibrated(device_info)
    if found is None:
        raise _refusal(version)
    return found


def switches() -> list[str]:
    """The RuleSet fields `renderer calibrate` searches: every boolean switch."""
    return [f.name for f in fields(RuleSet) if f.type in ("bool", bool)]


def calibration_identity(device_info: dict) -> dict:
    """What makes two lavapipes compute alike: the build (Mesa and LLVM), the vector width, the CPU's flags."""
    return {key: device_info.get(key) for key in ("driver_name", "driver_info", "device", "cpu", "cpu_flags")}


def calibration_key(device_info: dict) -> str:
    import hashlib

    return hashlib.sha256(json.dumps(calibration_identity(device_info), sort_keys=True).encode()).hexdigest()[:24]


def calibrations_dir() -> Path:
    from renderer.cachedir import cache_dir

    return cache_dir() / "calibrations"


def calibrated(device_info: dict) -> RuleSet | None:
    """The rule set `renderer calibrate` recorded for this exact driver (renderer/calibration), if any; a
    record that does not parse, or names another identity or other switches, is not used."""
    key = calibration_key(device_info)
    try:
        record = json.loads((calibrations_dir() / f"{key}.json").read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("schema") != 1 or record.get("key") != key:
        return None
    values = record.get("rules")
    if not isinstance(values, dict) or set(values) != set(switches()) or not all(
            isinstance(v, bool) for v in values.values()):
        return None
    parsed = parse_version(device_info.get("mesa_version") or device_info.get("driver_info", ""))
    series = parsed[:2] if parsed else (0, 0)
    probes = record.get("probes") if isinstance(record.get("probes"), dict) else {}
    note = (f"calibrated on this driver from {probes.get('rasterization', '?')} rasterization probes and "
            f"{probes.get('shader_math', '?')} shader-math probe")
    return RuleSet(f"calibrated-mesa-{series[0]}.{series[1]}", series, note, calibrated=note, **values)


def for_renderer(renderer) -> RuleSet:
    """The rule set of a VulkanRenderer's device."""
    return for_device(renderer.ctx.device_info())


def active() -> RuleSet:
    rules = _active.get()
    if rules is not None:
        return rules
    name = os.environ.get("RENDERER_REFERENCE_RULES")
    return by_name(name) if name else DEFAULT


def triangles_clip_xy(scene) -> bool:
    """Whether the active generation clips this scene's triangles against the x/y planes (see
    RuleSet.linear_rgba8): False only in llvmpipe's linear mode, which only a frame drawn with
    `linear_path` can take."""
    return not (active().linear_rgba8 and _linear_path.get() and linear_path_format(scene))


@contextlib.contextmanager
def using(rules: RuleSet, linear_path: bool = False):
    """Make `rules` active for the block; `linear_path`: the Vulkan frame it stands for was drawn with its
    color attachment alone (VulkanRenderer.render's `linear_path`), as lavapipe's rules are measured."""
    token = _active.set(rules)
    linear_token = _linear_path.set(linear_path)
    try:
        yield rules
    finally:
        _linear_path.reset(linear_token)
        _active.reset(token)
