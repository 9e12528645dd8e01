"""Accuracy: analytic ground truth, the speed-accuracy ladder, and the extreme cases.

`groundtruth` ray-casts the built-in sphere and plane in float64 and shades them with the project's
lighting formula, supersampled, so a rendered image can be scored in 8-bit levels against what the
scene means rather than against another rasterizer. `ladder` renders a fixed analytic scene over
shading x precision x tessellation x samples and reports frame time against error (and what each
feature costs); `extremes` probes depth precision, far-from-origin coordinates, degenerate geometry and
input limits on the scenes of `extremes_scenes`, and returns the figures, which `extremes_report` writes
into docs/extremes.md through the template extremes.md.j2. `cli` is `renderer bench --ladder`.
"""
