"""Which peers `renderer bench` knows, and how a peer is opened: the registry over one module per peer.

Takes peer names ("ours", "moderngl", "wgpu", "reference"); hands on opened peers (a missing package or
driver is reported as unavailable, never an error) to the harness (renderer/bench/harness.py), and the
frame of the peers' own scripts (benchmarks/peers/*.py: a peer doing `renderer render`'s job, exit 0 or 2).
The peers' packages are imported only when a peer opens.
"""

from __future__ import annotations

import sys

from .base import Unavailable, Unsupported, prepare_environment
from .peer_moderngl import ModernglPeer
from .peer_ours import OursPeer
from .peer_reference import ReferencePeer
from .peer_wgpu import WgpuPeer

PEER_NAMES = ("moderngl", "wgpu")
PEERS = {"ours": OursPeer, "moderngl": ModernglPeer, "wgpu": WgpuPeer, "reference": ReferencePeer}


def open_peers(names, log=print) -> tuple[dict, dict]:
    """Open each named peer; those that cannot open are listed with the reason, not raised."""
    peers, info = {}, {}
    for name in names:
        peer = PEERS[name]()
        try:
            info[name] = peer.open()
            peers[name] = peer
        except Unavailable as exc:
            info[name] = {"unavailable": str(exc)}
            log(f"{name}: unavailable: {exc}")
    return peers, info


def render_scene_file(peer_name: str, argv=None) -> int:
    """`renderer render SCENE -o OUT.png` done by a peer, for the whole-process start figures
    (benchmarks/peers/*_render.py). Exit 0 done, 2 unsupported scene or missing peer."""
    import argparse

    from ..output import write_png
    from ..scene import load_scene

    parser = argparse.ArgumentParser(description=f"{peer_name}'s equivalent of renderer render")
    parser.add_argument("scene")
    parser.add_argument("-o", "--output", required=True)
    args = parser.parse_args(argv)

    def draw(peer):
        frame = peer.prepare(load_scene(args.scene))
        write_png(args.output, frame.render())
        frame.close()

    return run_peer_script(peer_name, draw)


def run_peer_script(peer_name: str, body) -> int:
    """Open the peer, run body(peer), close it: the frame of benchmarks/peers/*.py. Exit 0, or 2 (one line)
    when the peer is missing or cannot draw the scene."""
    prepare_environment()
    peer = PEERS[peer_name]()
    try:
        peer.open()
        body(peer)
    except (Unsupported, Unavailable) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    finally:
        if hasattr(peer, "ctx"):
            peer.close()
    return 0
