"""Image comparison for CI: read two images, measure how they differ, report it.

Takes images as files (PNG 1-16 bit, .npy) or numpy arrays. Hands on the
pieces the `renderer diff` command and the pytest golden-image plugin share:
`read_image`/`image_from_array` (io), `compare_images` (compare.compare) with
`DiffOptions` giving a `DiffResult`, and the heatmap/JSON/HTML writers
(report). Differences are measured in 8-bit levels (|a-b|*255 on [0,1] values).
"""

# The function is re-exported as compare_images: binding the name `compare`
# here would shadow the renderer.imagediff.compare submodule.
from renderer.imagediff.compare import DiffOptions, DiffResult, MaxBad, Rect, parse_max_bad
from renderer.imagediff.compare import compare as compare_images
from renderer.imagediff.io import Image, image_from_array, read_image

__all__ = [
    "DiffOptions", "DiffResult", "Image", "MaxBad", "Rect",
    "compare_images", "image_from_array", "parse_max_bad", "read_image",
]
