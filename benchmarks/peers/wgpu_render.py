"""wgpu-py's equivalent of `renderer render SCENE -o OUT.png`, for the whole-process start figures.

Takes a scene file (phong or blinn objects, triangle lists, rgba8) and an output path; loads it with
the project's scene model (the same host work as `renderer render`: TOML, mesh, uniform packing),
draws it once with wgpu-py on its Vulkan backend, lavapipe (the WGSL twin of shaders/ in
renderer/bench/peers.py), and hands on an 8-bit RGBA PNG. Exit 0 done, 2 unsupported scene, 1 failure.
Run: python benchmarks/peers/wgpu_render.py scenes/x.toml -o out.png
"""

from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("-o", "--output", required=True)
    args = parser.parse_args(argv)
    from renderer.bench.peers import Unavailable, Unsupported, WgpuPeer, prepare_environment
    from renderer.output import write_png
    from renderer.scene import load_scene

    prepare_environment()
    scene = load_scene(args.scene)
    peer = WgpuPeer()
    try:
        peer.open()
        frame = peer.prepare(scene)
        write_png(args.output, frame.render())
        frame.close()
    except (Unsupported, Unavailable) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        if hasattr(peer, "device"):
            peer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
