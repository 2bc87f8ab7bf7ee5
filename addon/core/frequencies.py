"""Where a model is evaluated, its *frequency* (Gouraud 1971, Phong 1975): the one list.

Every backend, the panel, the command line and the render jobs read these names from here.
"""

#: One colour per face, from the face's true normal at its centroid.
FLAT = "flat"
#: One colour per vertex (per corner where the mesh has split normals), interpolated.
GOURAUD = "gouraud"
#: Per pixel with the smooth, interpolated normal ("Phong shading").
PHONG = "phong"
#: Per pixel with the face's true normal (a node-group look; no software twin).
FLAT_NORMAL = "flat_normal"

#: Computed per face or per vertex into a colour attribute (numpy pass, Geometry Nodes).
SOFTWARE = (FLAT, GOURAUD)
#: What a render job or a comparison sheet can ask for, in sheet order.
RENDERED = (FLAT, GOURAUD, PHONG)
#: Everything a material can show.
ALL = (PHONG, FLAT_NORMAL, FLAT, GOURAUD)

#: Other names a user may type for a frequency (the command line, the rasterizer).
ALIASES = {"pixel": PHONG, "per_pixel": PHONG, "vertex": GOURAUD, "face": FLAT}

#: The colour attribute holding each software frequency's colours.
ATTRIBUTES = {FLAT: "sm_flat", GOURAUD: "sm_gouraud"}
#: What a user reads for each frequency.
LABELS = {FLAT: "Flat", GOURAUD: "Gouraud", PHONG: "Per Pixel", FLAT_NORMAL: "Per Pixel, Flat Normal"}


def check(frequency: str, allowed=ALL) -> str:
    """``frequency`` if it is one of ``allowed``; else ValueError with the one message."""
    if frequency not in allowed:
        raise ValueError(f"frequency must be one of {', '.join(allowed)}; got {frequency!r}")
    return frequency
