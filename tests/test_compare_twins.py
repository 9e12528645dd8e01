"""renderer compare on custom shaders: an independent plain-numpy twin, exact and with injected bugs,
and a twin's bounded GLSL built-in (sin) judged by its bound at each element (tier: parity).

The issue's table: with the injections below the tool used to call the scene equivalent; each must now
be NOT equivalent with unknown differences in the stage the bug is in, and the exact twin equivalent.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from renderer.equivalence import compare_scene
from renderer.scene import load_scene, parse_scene

pytestmark = pytest.mark.parity  # the test tier (tests/conftest.py: every test has one)

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "tests" / "shaders"

SCENE = """
[output]
width = 128
height = 96
[camera]
projection = "perspective"
eye = [0, 0.6, 4]
target = [0, 0, 0]
fov_y = 40
near = 0.5
far = 20
[[lights]]
type = "directional"
direction = [-0.4, -0.6, -1.0]
[[materials]]
name = "m"
ambient = [0.05, 0.05, 0.08]
diffuse = [0.7, 0.55, 0.3]
[[objects]]
mesh = "sphere"
subdivisions = 24
material = "m"
vertex = "lambert.vert"
fragment = "lambert.frag"
twin = "lambert_twin.py"
[[objects]]
mesh = "cube"
material = "m"
vertex = "lambert.vert"
fragment = "lambert.frag"
twin = "lambert_twin.py"
transform = [{scale = [3, 0.1, 3]}, {translate = [0, -1.2, 0]}]
"""


@pytest.fixture
def twin_module():
    from reference.shaders import twin_module

    module_globals = vars(twin_module(SHADERS / "lambert_twin.py"))
    yield module_globals
    module_globals["MUTATION"] = None


def _compare(vulkan):
    return compare_scene(parse_scene(SCENE, str(SHADERS / "lambert.toml"), base_dir=SHADERS), vulkan)


def test_the_exact_independent_twin_is_equivalent_with_zero_mismatches(vulkan, twin_module):
    result = _compare(vulkan)
    assert result.equivalent, result.table()
    assert all(s.mismatches == 0 for s in result.stages.values()), result.table()
    assert result.stages["color"].elements > 0 and result.stages["varyings"].elements > 0


@pytest.mark.parametrize("mutation, stage", [("diffuse", "color"), ("red", "color"), ("depth", "vertex"),
                                             ("x", "vertex")])
def test_each_injection_into_the_twin_is_unknown_in_its_stage(vulkan, twin_module, mutation, stage):
    twin_module["MUTATION"] = mutation
    result = _compare(vulkan)
    assert not result.equivalent, result.table()
    assert result.stages[stage].count("unknown") > 0, result.table()
    if stage == "color":  # the bug is in the fragment twin: everything before it stays bit-identical
        assert all(result.stages[s].mismatches == 0 for s in ("vertex", "coverage", "depth", "varyings"))


def test_a_nan_against_a_number_is_unknown_in_a_float_image(vulkan, twin_module):
    twin_module["MUTATION"] = "nan"
    scene = parse_scene(SCENE.replace("height = 96", "height = 96\nformat = 'rgba32f'"),
                        str(SHADERS / "lambert.toml"), base_dir=SHADERS)
    result = compare_scene(scene, vulkan)
    assert not result.equivalent and result.stages["color"].count("unknown") > 0, result.table()
    json.dumps(result.report(), allow_nan=False)  # strict JSON even then


def _wobble_sin(monkeypatch, error: float):
    """Make the wobble twin's sin off by `error` (as if lavapipe's sin differed from numpy's by that)."""
    from reference import shaders

    twin_globals = vars(shaders.twin_module(ROOT / "scenes" / "shaders" / "wobble_twin.py"))
    real = twin_globals["sin"]
    monkeypatch.setitem(twin_globals, "sin", lambda x: real(x) + np.float32(error))


def _wobble():
    return load_scene(ROOT / "scenes" / "wobble.toml", {"output.width": 160, "output.height": 120})


def test_a_builtin_within_its_bound_is_explained_per_element(vulkan, monkeypatch):
    _wobble_sin(monkeypatch, 1e-4)  # inside sin's 2^-11 = 4.9e-4 bound
    result = compare_scene(_wobble(), vulkan)
    assert result.equivalent, result.table()
    vertex = result.stages["vertex"]
    stat = vertex.causes["built-in precision"]
    assert stat.elements == vertex.mismatches > 0
    assert 0 < stat.max_diff <= stat.budget
    # Coverage, depth, varyings and color follow from the moved vertices: the re-run reproduces them.
    for name in ("coverage", "depth", "varyings", "color"):
        stage = result.stages[name]
        assert set(stage.causes) <= {"upstream difference"}, (name, result.table())


def test_a_builtin_beyond_its_bound_is_unknown(vulkan, monkeypatch):
    _wobble_sin(monkeypatch, 2e-3)  # four times sin's bound
    result = compare_scene(_wobble(), vulkan)
    assert not result.equivalent
    assert result.stages["vertex"].count("unknown") > 0, result.table()


STRIPES = SCENE.replace('fragment = "lambert.frag"\ntwin = "lambert_twin.py"',
                        'fragment = "stripes.frag"\ntwin = "stripes_twin.py"')


@pytest.fixture
def stripes():
    from reference.shaders import twin_module

    module_globals = vars(twin_module(SHADERS / "stripes_twin.py"))
    yield module_globals
    module_globals["ERROR"] = module_globals["GREEN_ERROR"] = 0.0


def _stripes(vulkan):
    return compare_scene(parse_scene(STRIPES, str(SHADERS / "stripes.toml"), base_dir=SHADERS), vulkan)


@pytest.mark.parametrize("error", [0.0, 1e-4])
def test_a_fragment_builtin_within_its_bound_is_explained(vulkan, stripes, error):
    stripes["ERROR"] = error  # as if lavapipe's sin differed from numpy's by this (bound: 2^-11)
    result = _stripes(vulkan)
    assert result.equivalent, result.table()
    color = result.stages["color"]
    assert set(color.causes) <= {"built-in precision"}
    if error:
        stat = color.causes["built-in precision"]
        assert stat.elements == color.mismatches > 0 and stat.max_diff == 1
    assert all(result.stages[s].mismatches == 0 for s in ("vertex", "coverage", "depth", "varyings"))


def test_a_fragment_builtin_beyond_its_bound_is_unknown(vulkan, stripes):
    stripes["ERROR"] = 4e-3  # eight times the bound: half a level
    result = _stripes(vulkan)
    assert not result.equivalent and result.stages["color"].count("unknown") > 0, result.table()


def test_a_fragment_channel_that_does_not_depend_on_the_builtin_gets_no_budget(vulkan, stripes):
    """Green one level high in a twin whose sin feeds red only: the sin re-runs do not move green, so its
    budget is 0 and every green difference is unknown."""
    stripes["GREEN_ERROR"] = 1.0 / 255
    result = _stripes(vulkan)
    assert not result.equivalent, result.table()
    color = result.stages["color"]
    assert color.count("unknown") > 0 and color.causes["unknown"].budget == 0, result.table()


@pytest.mark.parametrize("mutation, code", [(None, 0), ("diffuse", 1)])
def test_cli_exit_code_and_report_for_a_mutated_twin(tmp_path, mutation, code):
    for name in ("lambert.vert", "lambert.frag", "lambert_twin.py"):
        shutil.copy(SHADERS / name, tmp_path / name)
    twin = tmp_path / "lambert_twin.py"
    twin.write_text(twin.read_text().replace("MUTATION = None", f"MUTATION = {mutation!r}"))
    (tmp_path / "scene.toml").write_text(SCENE)
    report = tmp_path / "r.json"
    proc = subprocess.run([sys.executable, "-m", "renderer", "compare", tmp_path / "scene.toml", "--report", report],
                          capture_output=True, text=True)
    assert proc.returncode == code, proc.stdout + proc.stderr
    data = json.loads(report.read_text())
    assert data["equivalent"] is (code == 0)
    unknown = data["stages"]["color"]["causes"].get("unknown", {"elements": 0})
    assert (unknown["elements"] > 0) is (code == 1)
    assert set(data["legend"]) == {"built-in precision", "upstream difference", "unknown"}
    assert len(data["worst"]) == (16 if code else 0)


EXP2 = SCENE.replace('vertex = "lambert.vert"\nfragment = "lambert.frag"\ntwin = "lambert_twin.py"',
                     'vertex = "exp2.vert"\nshading = "gouraud"\ntwin = "exp2_twin.py"')


def _exp2(vulkan, monkeypatch, z_ulps: int = 0):
    from reference.shaders import twin_module

    monkeypatch.setitem(vars(twin_module(SHADERS / "exp2_twin.py")), "Z_ULPS", z_ulps)  # restored after the test
    return _compare_text(vulkan, EXP2, "exp2.toml")


def _compare_text(vulkan, text: str, name: str):
    return compare_scene(parse_scene(text, str(SHADERS / name), base_dir=SHADERS), vulkan)


def test_a_twin_calling_exp2_is_equivalent_when_exact(vulkan, monkeypatch):
    result = _exp2(vulkan, monkeypatch)
    assert result.equivalent, result.table()
    assert result.stages["color"].elements > 0


@pytest.mark.parametrize("ulps", [1, 2])
def test_an_output_that_does_not_depend_on_the_builtin_gets_no_budget(vulkan, monkeypatch, ulps):
    """gl_Position.z a few ulps high in a twin whose exp2 feeds vertex_color only: the exp2 re-runs do
    not move z, so z's budget is 0 and the differences are unknown (they used to pass on the rounding
    allowance every output of such a twin got)."""
    result = _exp2(vulkan, monkeypatch, ulps)
    assert not result.equivalent, result.table()
    vertex = result.stages["vertex"]
    assert vertex.count("unknown") > 0 and vertex.causes["unknown"].budget == 0, result.table()
    assert vertex.causes["unknown"].max_diff > 0


def _wobble_world_normal_one_ulp_high(monkeypatch):
    """Make the wobble twin's world_normal (which no sin moves) one float32 ulp high at every vertex."""
    from reference import shaders

    twin_globals = vars(shaders.twin_module(ROOT / "scenes" / "shaders" / "wobble_twin.py"))
    real = twin_globals["vertex"]

    def one_ulp_high(u, attributes, **kwargs):
        out = real(u, attributes, **kwargs)
        normal = np.asarray(out["world_normal"])
        return out | {"world_normal": np.nextafter(normal, np.asarray(np.inf, normal.dtype))}

    monkeypatch.setitem(twin_globals, "vertex", one_ulp_high)


def test_the_wobble_twin_with_world_normal_one_ulp_high_is_not_equivalent(vulkan, monkeypatch):
    """world_normal does not depend on the wobble's sin: no budget, however close."""
    _wobble_world_normal_one_ulp_high(monkeypatch)
    result = compare_scene(_wobble(), vulkan)
    assert not result.equivalent, result.table()
    vertex = result.stages["vertex"]
    assert vertex.count("unknown") == vertex.mismatches > 0, result.table()


def _wobble_sin_ulps(monkeypatch, ulps: int):
    """Make the wobble twin's sin `ulps` of its own ulps off numpy's, and compare's vertex interval no wider
    than the reference's own value: every moved vertex is then judged by the witness search alone."""
    from reference import shaders
    from renderer import equivalence

    twin_globals = vars(shaders.twin_module(ROOT / "scenes" / "shaders" / "wobble_twin.py"))
    real = twin_globals["sin"]

    def moved(x):
        value = np.asarray(real(x))
        return (value + ulps * np.spacing(np.abs(value))).astype(value.dtype)

    monkeypatch.setitem(twin_globals, "sin", moved)
    own_interval = equivalence._Judge._vertex_interval

    def collapsed(self, index):
        # [nominal, nominal]: where no built-in moves the element; up to the next float64 where one does
        # (still an element the built-ins move, so a witness may explain it; no float32 lies in between).
        interval = own_interval(self, index)
        if interval is None:
            return None
        low, high = {}, {}
        for name in interval[0]:
            nominal = np.asarray(self.a.stages.vertex[index][name], np.float32).astype(np.float64)
            low[name] = nominal
            high[name] = np.where(interval[0][name] < interval[1][name], np.nextafter(nominal, np.inf), nominal)
        return low, high

    monkeypatch.setattr(equivalence._Judge, "_vertex_interval", collapsed)


@pytest.mark.parametrize("ulps", [-1, 3])
def test_a_vertex_outside_the_interval_is_explained_by_a_witness(vulkan, monkeypatch, ulps):
    """With the twin's sin a few ulps off and the interval reduced to the reference's value, every moved
    vertex is explained only because the twin, its sin moved back within its bound, gives lavapipe's
    vertex bit for bit (the rounding of a sum of products of both signs is not monotonic in the sin: an
    interval of the results at -bound and +bound can miss a value a sin in between gives)."""
    _wobble_sin_ulps(monkeypatch, ulps)
    result = compare_scene(_wobble(), vulkan)
    assert result.equivalent, result.table()
    vertex = result.stages["vertex"]
    assert vertex.mismatches > 0 and set(vertex.causes) == {"built-in precision"}, result.table()
    stat = vertex.causes["built-in precision"]
    assert 0 < stat.max_diff <= stat.budget


def test_a_vertex_no_witness_within_the_search_reproduces_is_unknown(vulkan, monkeypatch):
    """The twin's sin 200 ulps off: within sin's bound, but beyond the search's 64 ulps, so no witness
    is found; with the interval reduced to the reference's value the moved vertices are unknown."""
    _wobble_sin_ulps(monkeypatch, 200)
    result = compare_scene(_wobble(), vulkan)
    assert not result.equivalent
    assert result.stages["vertex"].count("unknown") > 0, result.table()


@pytest.mark.unit
def test_moved_by_ulps_moves_each_call_and_says_where_the_bound_holds():
    """The witness search's candidate results: the i-th call moved by its own k_i ulps (the last repeating),
    and `within` False wherever a moved result left that call's bound (per row, or for every row from a call
    on something else than the rows)."""
    from reference import shaders

    x = np.array([0.5, 1.0, 3.0], np.float32)
    with shaders.moved_by_ulps((2, -1)) as moves:
        first, second, third = shaders.sin(x), shaders.cos(x), shaders.sin(x)
    assert moves.calls == 3 and moves.within(3).all()
    assert np.array_equal(first, np.sin(x) + 2 * np.spacing(np.sin(x)))
    assert np.array_equal(second, np.cos(x) - np.spacing(np.abs(np.cos(x))))
    assert np.array_equal(third, np.sin(x) - np.spacing(np.sin(x)))
    # exp's bound is a few ulps of its value: 40 ulps leave it, 1 does not.
    for k, inside in ((1, True), (40, False)):
        with shaders.moved_by_ulps((k,)) as moves:
            shaders.exp(x)
        assert moves.within(3).tolist() == [inside] * 3
    # Per row: a call on the rows marks only the rows it left; a call on a uniform (one value) every row.
    with shaders.moved_by_ulps((0, 40)) as moves:  # exp's bound: 4 ulps at 0.5, 63 at 30
        shaders.sin(x), shaders.exp(np.array([0.5, 30.0, 0.5], np.float32))
    assert moves.within(3).tolist() == [False, True, False]
    with shaders.moved_by_ulps((1, 40)) as moves:
        shaders.sin(x), shaders.exp(np.float32(2.0))
    assert moves.within(3).tolist() == [False] * 3


def test_a_vertex_whose_unmoved_output_differs_gets_no_witness(vulkan, monkeypatch):
    """The twin's sin 1 ulp off (a witness reproduces gl_Position and world_position) and world_normal,
    which no sin moves, 1 ulp high: the vertex's differences are all unknown, the witnessed ones too (an
    element without budget is never explained, so neither is the vertex it belongs to)."""
    _wobble_sin_ulps(monkeypatch, 1)
    _wobble_world_normal_one_ulp_high(monkeypatch)
    result = compare_scene(_wobble(), vulkan)
    vertex = result.stages["vertex"]
    assert not result.equivalent and vertex.count("built-in precision") == 0, result.table()


TWIST_TRIANGLES = """
[output]
width = 64
height = 64
[camera]
projection = "perspective"
eye = [0, 0.5, 3]
target = [0, 0, 0]
fov_y = 50
near = 0.5
far = 20
[shaders]
defines = {TWIST = 1.7}
[[lights]]
type = "directional"
direction = [-0.4, -0.6, -1.0]
[[objects]]
vertices = [[0.5, 0.3, 0.5], [-0.6, 0.2, -0.6], [0.4, -0.7, 0.4],
            [-0.3, -0.4, -0.3], [0.8, 0.6, 0.8], [-0.2, 0.9, -0.2]]
normals = [[0.6, 0.5, 0.6], [-0.5, 0.7, -0.5], [0.3, -0.9, 0.3], [-0.7, 0.1, -0.7], [0.4, 0.8, 0.4], [-0.6, 0.5, -0.6]]
shading = "phong"
vertex = "../../scenes/shaders/twist.vert"
twin = "../../scenes/shaders/twist_twin.py"
"""


def test_two_builtins_that_cancel_when_moved_alike_are_moved_each_on_its_own(vulkan, monkeypatch):
    """twist.vert's p.z = c * z - s * x at vertices with x = z: moving cos and sin by the same bound leaves
    it where it was ((c + b) z - (s + b) x), so those two runs would give it no budget; the interval runs
    at every corner of the (cos, sin) box move it. With the twin's cos 1e-4 off (a fifth of its bound),
    every difference is explained."""
    from reference import shaders

    twin_globals = vars(shaders.twin_module(ROOT / "scenes" / "shaders" / "twist_twin.py"))
    real = twin_globals["cos"]
    monkeypatch.setitem(twin_globals, "cos", lambda x: real(x) + np.float32(1e-4))
    result = compare_scene(parse_scene(TWIST_TRIANGLES, str(SHADERS / "twist.toml"), base_dir=SHADERS), vulkan)
    assert result.equivalent, result.table()
    vertex = result.stages["vertex"]
    assert vertex.mismatches > 0 and set(vertex.causes) == {"built-in precision"}, result.table()
