"""moderngl's equivalent of `renderer render SCENE -o OUT.png`, for the whole-process start figures.

Takes a scene file (phong or blinn objects, triangle lists, rgba8) and an output path; loads it with
the project's scene model (the same host work as `renderer render`: TOML, mesh, uniform packing),
draws it once with moderngl on llvmpipe through EGL (the GLSL 330 twin of shaders/ in
renderer/bench/shaders/), and hands on an 8-bit RGBA PNG. Exit 0 done, 2 unsupported scene, 1 failure.
Run: python benchmarks/peers/moderngl_render.py scenes/x.toml -o out.png
"""

import sys

from renderer.bench.peers import render_scene_file

if __name__ == "__main__":
    sys.exit(render_scene_file("moderngl"))
