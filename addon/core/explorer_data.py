"""What the explorer page embeds besides its script: each model's description and emitted
JavaScript, the tessellated spheres, the albedo quadrature and the plots' constants."""

from __future__ import annotations

import math

import numpy as np

from . import brdf, geometry, ir, primitives
from .js_backend import emit, input_layout
from .lobes import LOBE_ANGLES, LUMINANCE
from .plots import PALETTE

#: The sphere tessellations the page offers (segments; rings are half as many).
SPHERE_SEGMENTS = (4, 6, 8, 12, 16, 24, 32, 48, 64)
DEFAULT_SEGMENTS = 16

#: The page's live albedo quadrature: coarser than the docs' (brdf.ALBEDO_NODES), so a
#: slider stays interactive; the tests compare it with numpy at these same nodes.
PAGE_ALBEDO_NODES = (48, 96)

#: Models shown when the page opens (the first two of these that are loaded).
DEFAULT_MODELS = ("blinn_phong", "cook_torrance")

SPHERE_SIZE = 256


def _finite(x):
    return x if x is not None and math.isfinite(x) else None


def model_entry(model) -> dict:
    """What the page knows of one model: its description, the parameters its directional
    form reads (with their specs; a colour band is one, which the page's band editor
    changes) and the emitted JavaScript: shade writes one light's colour alone (the lobe,
    the albedo) to out[0..2] and with the ambient (the sphere) to out[3..5], both through
    the model's result formula where it has one (``brdf.one_light``)."""
    outputs = list(brdf.one_light(model))
    read = ir.inputs_of(outputs)
    names = [n for n in model.inputs if n in read]
    parameters = {n: model.inputs[n].ir_type for n in names}
    code = emit(outputs, parameters, brdf.DIRECTION_INPUTS)
    inputs = []
    for name in names:
        spec = model.inputs[name]
        inputs.append({"name": name, "type": spec.type, "default": spec.default,
                       "description": spec.description, "min": _finite(spec.min),
                       "max": _finite(spec.max), "soft_max": _finite(spec.soft_max),
                       "choices": list(spec.choices)})
    return {"id": model.id, "name": model.name, "year": model.year, "summary": model.summary,
            "inputs": inputs, "layout": input_layout(parameters), "code": code}


def sphere_meshes(segments=SPHERE_SEGMENTS) -> dict:
    """{segments: {positions, triangles, faces, face_normals}} of unit UV spheres with
    their poles on the screen's vertical axis (x right, y up, z towards the viewer).
    Triangles fan each face; ``faces`` gives each triangle's face."""
    turn = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])  # z up -> y up
    meshes = {}
    for count in segments:
        positions, corner_verts, face_offsets, _ = primitives.uv_sphere(count, max(2, count // 2))
        positions = positions.astype(np.float64) @ turn.T
        normals, _ = geometry.face_normals(positions, corner_verts, face_offsets, np.float64)
        triangles, faces = [], []
        for f, (a, b) in enumerate(zip(face_offsets[:-1], face_offsets[1:])):
            corners = corner_verts[a:b].tolist()
            for k in range(1, len(corners) - 1):
                triangles += [corners[0], corners[k], corners[k + 1]]
                faces.append(f)
        meshes[count] = {"positions": np.round(positions, 6).ravel().tolist(),
                         "triangles": triangles, "faces": faces,
                         "face_normals": np.round(normals, 6).ravel().tolist()}
    return meshes


def page_data(models) -> dict:
    directions, weights = brdf.hemisphere_quadrature(*PAGE_ALBEDO_NODES)
    ids = [m.id for m in models]
    shown = [i for i in DEFAULT_MODELS if i in ids][:2] or ids[:2]
    return {
        "lobe_angles": [float(a) for a in LOBE_ANGLES],
        "albedo_angles": [float(a) for a in brdf.ALBEDO_ANGLES],
        "quadrature": {"directions": directions.ravel().tolist(),
                       "weights": (weights * directions[:, 2]).tolist()},
        "luminance": [float(c) for c in LUMINANCE],
        "palette": ["#%02x%02x%02x" % tuple(c) for c in PALETTE],
        "spheres": sphere_meshes(),
        "default_segments": DEFAULT_SEGMENTS,
        "sphere_size": SPHERE_SIZE,
        "default_models": shown,
    }

