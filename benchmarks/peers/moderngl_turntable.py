"""moderngl's equivalent of `renderer render SCENE --frames N --orbit 360 -o f_%04d.png`, a plain loop.

Takes a scene file (phong or blinn objects, triangle lists, rgba8), --width/--height/--frames/--orbit and a
%d output pattern; loads the scene with the project's scene model, makes its buffers once, then per frame
rewrites the uniform buffers, draws with moderngl on llvmpipe through EGL, reads the pixels back and writes
the PNG, one frame after another: with Pillow's Image.save and its defaults, as a plain loop would, or with
`--writer project` the project's writer at `--png-level`. For the turntable figure of `renderer bench --peers`
(renderer/bench/sequences.py). Exit 0 done, 2 unsupported scene, 1 failure.
"""

import sys

from renderer.bench.sequences import turntable_loop

if __name__ == "__main__":
    sys.exit(turntable_loop("moderngl"))
