"""Benchmarks shipped with the renderer: `renderer bench` (cli.py) and the peer harness.

The modules: cli.py (the subcommand), harness.py (checks and timings), cases.py (the scenes, built with
SceneBuilder), sequences.py (many objects, the turntable), report.py (text and plot), peers.py (the
registry) over base.py (what peers share) and one module per peer: peer_ours, peer_moderngl, peer_wgpu,
peer_reference, whose shaders are files in shaders/. Takes nothing at import time: the peers (moderngl,
wgpu-py, matplotlib for plots) are optional extras (`pip install .[bench]`) imported only when a run asks
for them, and the renderer and its tests never need them. Hands on the `renderer bench` subcommand to
renderer/cli.py.
"""
