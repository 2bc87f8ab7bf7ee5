"""Shadows in the live colours: per casting light and caster, the numpy pass's shadow ray
(``core.raycast``'s self-hit and own-face rules) as Raycast nodes against the caster's own
geometry, and the casters' size that the self-hit rule scales with."""

from __future__ import annotations



from ..node_build import math_node
from ...reading.sockets import MATH_INPUTS, socket_in, socket_out
from .groups import CASTER_SIZE_KIND, SHADOW_RAY_KIND, ensure_static_group, group_node
from .primitives import link, matrix_columns, matrix_times, new_node, vector_math


# --------------------------------------------------------------------------------------
# Shadows: one Raycast per casting light per caster, the numpy pass's rule
# --------------------------------------------------------------------------------------

#: A sun's shadow ray length in world units (numpy: unbounded): far beyond any scene.
SUN_RAY_LENGTH = 1e30

def ensure_caster_size_group():
    """``SM GN caster size``: the largest absolute world coordinate of a geometry's points
    (Geometry, Transform -> Size)."""

    def build(tree, given, out):
        world = matrix_times(tree, matrix_columns(tree, given["Transform"], (-600, 0), None),
                       socket_out(new_node(tree, "GeometryNodeInputPosition", (-300, 300)),
                                  "Position"),
                       True, (0, 0), "world position", None)
        absolute = vector_math(tree, "ABSOLUTE", world, None, (600, 0))
        split = new_node(tree, "ShaderNodeSeparateXYZ", (750, 0))
        link(tree, absolute, socket_in(split, "Vector"))
        most = math_node(tree, "MAXIMUM", socket_out(split, "X"), socket_out(split, "Y"), (900, 0))
        most = math_node(tree, "MAXIMUM", most, socket_out(split, "Z"), (1050, 0))
        statistic = new_node(tree, "GeometryNodeAttributeStatistic", (1200, 0),
                          domain="POINT", data_type="FLOAT")
        link(tree, given["Geometry"], statistic.inputs["Geometry"])
        link(tree, most, statistic.inputs["Attribute"])
        link(tree, statistic.outputs["Max"], out["Size"])

    return ensure_static_group(CASTER_SIZE_KIND, "SM GN caster size",
                          [("OUTPUT", "Size", "NodeSocketFloat"),
                           ("INPUT", "Geometry", "NodeSocketGeometry"),
                           ("INPUT", "Transform", "NodeSocketMatrix")], build)

def ensure_shadow_ray_group():
    """``SM GN shadow ray``: 1 where a caster (Geometry in its own space, Transform its
    world matrix) blocks the ray from Start along the unit Direction for Reach (world
    units), with the self-hit rule of Min Distance and the own-face rule: Own Face, the
    index of the caster's face the ray starts from (flat), Own Vertex, the vertex it starts
    from, whose faces are its own (Gouraud); -1: none. 0 elsewhere (``caster_blocks``)."""

    def build(tree, given, out):
        invert = new_node(tree, "FunctionNodeInvertMatrix", (-600, -600))
        transpose = new_node(tree, "FunctionNodeTransposeMatrix", (-450, -600))
        link(tree, given["Transform"], socket_in(invert, "Matrix"))
        link(tree, socket_out(invert, "Matrix"), socket_in(transpose, "Matrix"))
        to_local = matrix_columns(tree, socket_out(invert, "Matrix"), (-300, -600), None)
        normal_out = matrix_columns(tree, socket_out(transpose, "Matrix"), (-300, -1100), None, 3)
        link(tree, caster_blocks(tree, given["Geometry"], to_local, normal_out,
                                   given["Start"], given["Direction"], given["Reach"],
                                   given["Min Distance"], (0, 0), None, given["Own Face"],
                                   given["Own Vertex"]),
              out["Blocked"])

    return ensure_static_group(SHADOW_RAY_KIND, "SM GN shadow ray",
                          [("OUTPUT", "Blocked", "NodeSocketFloat"),
                           ("INPUT", "Geometry", "NodeSocketGeometry"),
                           ("INPUT", "Transform", "NodeSocketMatrix"),
                           ("INPUT", "Start", "NodeSocketVector"),
                           ("INPUT", "Direction", "NodeSocketVector"),
                           ("INPUT", "Reach", "NodeSocketFloat"),
                           ("INPUT", "Min Distance", "NodeSocketFloat"),
                           ("INPUT", "Own Face", "NodeSocketFloat"),
                           ("INPUT", "Own Vertex", "NodeSocketFloat")], build)

def scene_scale(tree, casters, location, frame):
    """max(1, the largest absolute world coordinate of the casters' points): the ray
    caster's ``scale``, so the self-hit distance is the numpy pass's."""
    x, y = location
    largest = 1.0
    for number, caster in enumerate(casters):
        size = group_node(tree, ensure_caster_size_group(), (x, y - 200 * number),
                           "caster size", frame, geometry=caster.geometry,
                           transform=caster.transform)
        largest = math_node(tree, "MAXIMUM", socket_out(size, "Size"), largest, (x + 200, y - 200 * number),
                        frame=frame)
    return largest

#: Raycasts per shadow ray and caster: Blender's Raycast gives the closest hit only, so
#: where it is one the self-hit rule rejects (a face next to the point, met at a grazing
#: angle near a terminator: measured on a torus), the next cast goes on from there.
SHADOW_RAY_CASTS = 2

def hit_face_index(tree, cast, location, frame):
    """Make ``cast`` (a Raycast) give the index of the face it hits as its Attribute. Its
    'Nearest' sampling takes the field at the hit triangle's nearest corner (measured on
    4.5 and 5.3: an Index field gives corner indices), so the field is each corner's face
    (Face of Corner); a float, exact up to 2^24 faces. Blender 4.x has the sampling as
    the node's ``mapping``, 5.x as its Interpolation menu input."""
    if "Interpolation" in cast.inputs:
        cast.inputs["Interpolation"].default_value = "Nearest"
    else:
        cast.mapping = "NEAREST"
    face = new_node(tree, "GeometryNodeFaceOfCorner", location, "hit face")
    face.parent = frame
    link(tree, face.outputs["Face Index"], cast.inputs["Attribute"])

#: Corners of a hit face compared with the ray's own vertex (Gouraud's own-face rule): a
#: face of more corners is one of the vertex's own only through its first ones (its
#: triangles through the vertex are skipped by the plane rule anyway).
OWN_VERTEX_CORNERS = 4

def face_has_vertex(tree, face, vertex, location, frame):
    """1 where ``face`` (a face index of the shaded mesh) has a corner at ``vertex``, among
    its first OWN_VERTEX_CORNERS corners; 0 elsewhere (and for vertex -1)."""
    x, y = location
    found = None
    for k in range(OWN_VERTEX_CORNERS):
        corners = new_node(tree, "GeometryNodeCornersOfFace", (x, y - 180 * k), "corner of hit face")
        corners.parent = frame
        link(tree, face, corners.inputs["Face Index"])
        corners.inputs["Sort Index"].default_value = k
        of = new_node(tree, "GeometryNodeVertexOfCorner", (x + 180, y - 180 * k))
        of.parent = frame
        link(tree, corners.outputs["Corner Index"], of.inputs["Corner Index"])
        same = math_node(tree, "COMPARE", of.outputs["Vertex Index"], vertex,
                     (x + 360, y - 180 * k), frame=frame)
        socket_in(same.node, MATH_INPUTS[2]).default_value = 0.5  # integer-valued floats
        exists = math_node(tree, "LESS_THAN", float(k), corners.outputs["Total"],
                       (x + 360, y - 180 * k - 90), frame=frame)
        here = math_node(tree, "MULTIPLY", same, exists, (x + 520, y - 180 * k), frame=frame)
        found = here if found is None else math_node(tree, "MAXIMUM", found, here,
                                                 (x + 680, y - 180 * k), frame=frame)
    return found

def caster_blocks(tree, geometry, to_local, normal_out, start, direction, reach,
                   min_distance, location, frame, own_face=None, own_vertex=None):
    """1 where ``caster`` blocks the ray from ``start`` (world, ``min_distance`` past the
    point) along the unit ``direction`` for ``reach`` (world), 0 elsewhere. The ray is
    taken into the caster's space (the hit or miss of a segment is kept by an affine map);
    a hit counts only where the point is farther than ``min_distance`` from the hit
    triangle's plane: (distance from the point) |d . n_world| with
    d . n_world = (caster's d) . n / |n_world|; and, the own-face rule (``core.raycast``),
    only where the hit face is not ``own_face`` (a socket: the face the ray starts from,
    -1 for none), so a bent quad does not shadow its own centroid, nor a face with a corner
    at ``own_vertex`` (the vertex the ray starts from, -1 for none)."""
    x, y = location
    source = matrix_times(tree, to_local, start, True, (x, y), "ray start (caster)", frame)
    along = matrix_times(tree, to_local, direction, False, (x, y - 350),
                   "ray direction (caster)", frame)
    stretch = vector_math(tree, "LENGTH", along, None, (x + 600, y - 350), frame=frame,
                      output="Value")  # caster units per world unit along the ray
    begin, remaining, going, blocked = min_distance, reach, None, None
    for number in range(SHADOW_RAY_CASTS):
        cx, cy = x + 900 + 1600 * number, y
        length = math_node(tree, "MULTIPLY", stretch, remaining, (cx - 150, cy - 150),
                       frame=frame)
        if going is not None:  # only where the previous hit did not count
            length = math_node(tree, "MULTIPLY", length, going, (cx - 150, cy - 250), frame=frame)
        cast = new_node(tree, "GeometryNodeRaycast", (cx, cy), "shadow ray")
        cast.parent = frame
        link(tree, geometry, cast.inputs["Target Geometry"])
        if own_face is not None:
            hit_face_index(tree, cast, (cx - 200, cy + 150), frame)
        link(tree, source, cast.inputs["Source Position"])
        link(tree, along, cast.inputs["Ray Direction"])
        link(tree, length, cast.inputs["Ray Length"])
        t = math_node(tree, "DIVIDE", cast.outputs["Hit Distance"], stretch, (cx + 200, cy),
                  frame=frame)
        from_point = math_node(tree, "ADD", t, begin, (cx + 350, cy), frame=frame)
        dot = new_node(tree, "ShaderNodeVectorMath", (cx + 200, cy - 150),
                    operation="DOT_PRODUCT")
        dot.parent = frame
        link(tree, along, socket_in(dot, "Vector"))
        link(tree, cast.outputs["Hit Normal"], socket_in(dot, "Vector_001"))
        cosine = math_node(tree, "ABSOLUTE", dot.outputs["Value"], None, (cx + 350, cy - 150),
                       frame=frame)
        height = math_node(tree, "MULTIPLY", from_point, cosine, (cx + 500, cy), frame=frame)
        normal = matrix_times(tree, normal_out, cast.outputs["Hit Normal"], False,
                        (cx + 200, cy - 300), "hit normal (world)", frame)
        scale = vector_math(tree, "LENGTH", normal, None, (cx + 800, cy - 300), frame=frame,
                        output="Value")
        near = math_node(tree, "MULTIPLY", scale, min_distance, (cx + 950, cy - 300),
                     frame=frame)
        beyond = math_node(tree, "GREATER_THAN", height, near, (cx + 1100, cy),
                       "beyond the self-hit distance", frame)
        if own_face is not None:  # |hit face - own face| > 0.5: another face
            other = math_node(tree, "SUBTRACT", cast.outputs["Attribute"], own_face,
                          (cx + 950, cy + 150), frame=frame)
            other = math_node(tree, "GREATER_THAN", math_node(tree, "ABSOLUTE", other, None,
                                                      (cx + 1100, cy + 150), frame=frame),
                          0.5, (cx + 1250, cy + 150), "not its own face", frame)
            if own_vertex is not None:
                around = face_has_vertex(tree, cast.outputs["Attribute"], own_vertex,
                                          (cx + 950, cy + 900), frame)
                other = math_node(tree, "MULTIPLY", other, math_node(
                    tree, "SUBTRACT", 1.0, around, (cx + 1650, cy + 900), frame=frame),
                    (cx + 1650, cy + 150), "not a face of its vertex", frame)
            beyond = math_node(tree, "MULTIPLY", beyond, other, (cx + 1250, cy + 50),
                           frame=frame)
        counts = math_node(tree, "MULTIPLY", cast.outputs["Is Hit"], beyond, (cx + 1250, cy),
                       frame=frame)
        blocked = counts if blocked is None else math_node(tree, "MAXIMUM", blocked, counts,
                                                       (cx + 1400, cy), frame=frame)
        if number + 1 == SHADOW_RAY_CASTS:
            break
        going = math_node(tree, "SUBTRACT", cast.outputs["Is Hit"], counts, (cx + 1250, cy - 150),
                      "hit rejected: go on", frame)
        step = vector_math(tree, "SCALE", along, min_distance, (cx + 200, cy - 500), frame=frame)
        source = vector_math(tree, "ADD", cast.outputs["Hit Position"], step, (cx + 350, cy - 500),
                         frame=frame)
        begin = math_node(tree, "ADD", from_point, min_distance, (cx + 500, cy - 500), frame=frame)
        end = math_node(tree, "ADD", reach, min_distance, (cx + 500, cy - 600), frame=frame)
        remaining = math_node(tree, "MAXIMUM", math_node(tree, "SUBTRACT", end, begin,
                                                 (cx + 650, cy - 600), frame=frame),
                          0.0, (cx + 800, cy - 600), frame=frame)
    return blocked

def visibility(tree, casters, light_vector, kind, world_p, min_distance, location, frame,
                own_face=None, own_vertex=None):
    """1 where no caster is hit between the point and the light (its centre, or towards
    the sun), 0 where one is: the numpy pass's rule (``core.raycast``). The ray starts
    ``min_distance`` along itself from the point and stops as far before the light (so
    the point's own faces are never hit); a hit counts only where the point is farther
    than ``min_distance`` from the hit triangle's plane (coplanar faces, grazing light),
    and, on the first caster, not on ``own_face`` (a socket: the face index flat points
    start from when the shaded mesh casts) nor on a face with a corner at ``own_vertex``
    (Gouraud's vertex); None: every face may hit.
    Blender's Raycast gives the closest hit only: a rejected grazing hit hides what lies
    beyond it on that ray (docs/geometry-nodes.md)."""
    x, y = location
    if kind == "SUN":
        direction = light_vector  # the unit vector towards the sun
        reach = SUN_RAY_LENGTH
    else:
        offset = vector_math(tree, "SUBTRACT", light_vector, world_p, (x, y), frame=frame)
        distance = vector_math(tree, "LENGTH", offset, None, (x + 150, y - 60), frame=frame,
                           output="Value")
        direction = vector_math(tree, "NORMALIZE", offset, None, (x + 150, y), frame=frame)
        reach = math_node(tree, "MULTIPLY_ADD", min_distance, -2.0, (x + 300, y - 60),
                      frame=frame)
        link(tree, distance, socket_in(reach.node, "Value_002"))
    step = vector_math(tree, "SCALE", direction, min_distance, (x + 300, y), frame=frame)
    start = vector_math(tree, "ADD", world_p, step, (x + 450, y), "shadow ray start",
                    frame=frame)
    blocked = None
    for number, caster in enumerate(casters):
        ray = group_node(tree, ensure_shadow_ray_group(), (x + 600, y - 200 * number),
                          "shadow ray", frame, geometry=caster.geometry,
                          transform=caster.transform, start=start, direction=direction,
                          min_distance=min_distance)
        for name, own in (("Own Face", own_face), ("Own Vertex", own_vertex)):
            if number == 0 and own is not None:
                link(tree, own, ray.inputs[name])
            else:
                ray.inputs[name].default_value = -1.0
        if isinstance(reach, float):
            ray.inputs["Reach"].default_value = reach
        else:
            link(tree, reach, ray.inputs["Reach"])
        hit = socket_out(ray, "Blocked")
        blocked = hit if blocked is None else math_node(tree, "MAXIMUM", blocked, hit,
                                                    (x + 800, y - 200 * number), frame=frame)
    visible = math_node(tree, "SUBTRACT", 1.0, blocked, (x + 1000, y), "visible", frame)
    return visible
