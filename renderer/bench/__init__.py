"""Benchmarks shipped with the renderer: `renderer bench` (cli.py) and the peer harness (peers.py).

Takes nothing at import time: the peers (moderngl, wgpu-py, matplotlib for plots) are optional
extras (`pip install .[bench]`) imported only when a run asks for them, and the renderer and its
tests never need them. Hands on the `renderer bench` subcommand to renderer/cli.py.
"""
