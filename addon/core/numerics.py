"""Every tolerance and numerical threshold of the core, named once.

Shading runs in float32 (what Blender's buffers hold); float64 is the reference.
"""

import numpy as np

#: Integer exponents up to this are computed by repeated squaring (exact, faster than pow).
MAX_INTEGER_POWER = 64

#: Below this, x^p rounds to exactly 1 for every positive float64 x (p |ln x| < 2^-53).
NEGLIGIBLE_EXPONENT = 1e-18

#: A face whose Newell vector is shorter than this (relative to its size) has no normal.
DEGENERATE_FACE_RELATIVE_AREA = 1e-12

#: The smallest vector length that can be normalized in each precision without the squared
#: length underflowing to zero (float32 subnormals start at 1.2e-38; sqrt of that is 1e-19).
MIN_NORMALIZABLE_LENGTH = {np.dtype(np.float32): 1e-18, np.dtype(np.float64): 1e-150}

#: Default number of points evaluated at once: small enough that a program's temporaries
#: stay in the CPU cache, large enough that numpy's per-call overhead is amortised.
DEFAULT_CHUNK = 16384

#: The self-hit rule of the ray caster (core/raycast.py): a ray's hits count only beyond
#: this distance times the scene's size (its largest absolute coordinate, at least 1), so
#: a shaded point is never hidden by its own faces. About 80 float32 ulps of the scene's
#: size; measured in tests/core/test_raycast.py on a plane of many triangles at grazing
#: light and on a smooth sphere (docs/shadows.md).
SELF_HIT_RELATIVE_DISTANCE = 1e-5

#: The ray caster's boxes are this much (times the scene's size) larger on every side than
#: the triangles they hold: about 8 float32 ulps, more than the rounding of a slab test's
#: distances, so a ray through a shared vertex or along a flat plane's box is never lost.
BOX_PAD_RELATIVE = 1e-6

#: The ray caster's triangles are this much larger in barycentric units (every edge moved
#: out by this fraction of the triangle's height), so that float32 rounding cannot open a
#: crack at a shared edge or vertex (docs/shadows.md).
BARYCENTRIC_TOLERANCE = 1e-6

#: The comparison reference's Cycles samples per pixel. 128 takes about 17 s for the
#: lookdev sample on 2 CPU cores (the main command about 20 s in all); 32 gave RMSEs within
#: 1 % of these (the cells' differences from the reference are shadows, bounce light and
#: the BRDFs, not noise).
REFERENCE_SAMPLES = 128
