"""Shadows in the core shading: a sphere above a plane under a point light, a sun and a
spot; points inside the analytic shadow get exactly the ambient, points outside it exactly
the classic formula; no visibility is today's formula bit for bit; self-shadowing of a
torus against an independent brute force."""

import math

import numpy as np
import pytest

from addon.core import Light, View, bundled, primitives, shade_points
from addon.core.raycast import RayCaster, triangulate
from addon.core.shadows import VisibilityCache, visibility
from addon.core.shading import light_term_nonzero

from .test_raycast import brute_force

CENTRE = np.array([0.0, 0.0, 1.5])
RADIUS = 1.0
SEGMENTS, RINGS = 32, 16
VIEW = View(position=(0.0, -6.0, 8.0))
LIGHTS = {
    "point": Light("POINT", 2000.0, position=(0.6, 0.4, 5.0), name="point"),
    "sun": Light("SUN", 3.0, direction=(-0.25, -0.15, -1.0), name="sun"),
    "spot": Light("SPOT", 3000.0, position=(-0.5, 0.3, 5.5), direction=(0.1, -0.06, -1.0),
                  spot_size=math.radians(90), spot_blend=0.2, name="spot"),
}


@pytest.fixture(scope="module")
def scene():
    """The plane (flat grid of 48 x 48 quads, 8 m) and the sphere, as one caster."""
    plane, plane_corners, plane_offsets = primitives.grid(48, 8.0)
    sphere, sphere_corners, sphere_offsets, _ = primitives.uv_sphere(SEGMENTS, RINGS, RADIUS)
    sphere = sphere + CENTRE.astype(np.float32)
    vertices = np.concatenate([plane, sphere])
    triangles = np.concatenate([triangulate(plane_corners, plane_offsets),
                                triangulate(sphere_corners, sphere_offsets) + len(plane)])
    centres = plane[plane_corners.reshape(-1, 4)].mean(axis=1)
    return {"caster": RayCaster(vertices, triangles), "vertices": plane, "centres": centres,
            "vertices_sphere": sphere, "triangles": triangles, "all_vertices": vertices}


def segment_distance_to_centre(points, light):
    """Distance from the sphere's centre to each shadow ray's segment (point -> light)."""
    if light.kind == "SUN":
        d = -np.asarray(light.direction, float)
        d = np.broadcast_to(d / np.linalg.norm(d), points.shape)
        length = np.full(len(points), np.inf)
    else:
        d = np.asarray(light.position, float) - points
        length = np.linalg.norm(d, axis=1)
        d = d / length[:, None]
    along = np.clip(np.einsum("ij,ij->i", CENTRE - points, d), 0, length)
    return np.linalg.norm(points + along[:, None] * d - CENTRE, axis=1)


@pytest.mark.parametrize("kind", ["point", "sun", "spot"])
@pytest.mark.parametrize("where", ["vertices", "centres"])  # Gouraud, flat
def test_sphere_shadow_on_the_plane(scene, kind, where):
    model = bundled()["blinn_phong"]
    params = {"ambient": (0.01, 0.02, 0.03)}
    light = LIGHTS[kind]
    points = scene[where].astype(np.float32)
    normals = np.broadcast_to(np.float32([0, 0, 1]), points.shape)
    vis = visibility(scene["caster"], model, points, normals, [light], VIEW, params)
    shadowed = shade_points(model, points, normals, [light], VIEW, params, visibility=vis)
    classic = shade_points(model, points, normals, [light], VIEW, params)
    distance = segment_distance_to_centre(points.astype(float), light)
    # the faceted sphere lies between its inscribed and its circumscribed sphere
    inscribed = RADIUS * math.cos(math.pi / SEGMENTS) * math.cos(math.pi / RINGS)
    inside = distance < inscribed - 0.02
    outside = distance > RADIUS + 0.02
    lit = classic.colors.max(axis=1) > 0.05
    assert (inside & lit).sum() > 20 and (outside & lit).sum() > 200  # the test means something
    np.testing.assert_array_equal(shadowed.colors[inside],
                                  np.broadcast_to(np.float32(params["ambient"]),
                                                  shadowed.colors[inside].shape))
    np.testing.assert_array_equal(shadowed.colors[outside], classic.colors[outside])


def test_no_visibility_is_the_classic_formula_bit_for_bit(scene):
    model = bundled()["blinn_phong"]
    points = scene["vertices"]
    normals = np.broadcast_to(np.float32([0, 0, 1]), points.shape)
    lights = list(LIGHTS.values())
    classic = shade_points(model, points, normals, lights, VIEW)
    assert np.array_equal(shade_points(model, points, normals, lights, VIEW,
                                       visibility={}).colors, classic.colors)
    ones = {i: np.ones(len(points), np.float32) for i in range(3)}
    assert np.array_equal(shade_points(model, points, normals, lights, VIEW,
                                       visibility=ones).colors, classic.colors)
    # a light that does not cast gets no visibility; no caster gives none at all
    quiet = [LIGHTS["point"], Light("SUN", 3.0, casts_shadow=False)]
    assert list(visibility(scene["caster"], model, points, normals, quiet, VIEW)) == [0]
    assert visibility(None, model, points, normals, quiet, VIEW) == {}


def test_rays_only_where_the_term_is_not_zero(scene):
    """Points facing away from the light (and outside a spot's cone) get no ray."""
    model = bundled()["lambert"]
    points = scene["vertices_sphere"]
    normals = (points - CENTRE).astype(np.float32)
    light = LIGHTS["point"]
    needed = light_term_nonzero(model, points, normals, light, VIEW)
    facing = np.einsum("ij,ij->i", normals, np.float32(light.position) - points) > 0
    assert np.array_equal(needed, facing)
    stats = {}
    visibility(scene["caster"], model, points, normals, [light], VIEW, stats=stats)
    assert stats == {"rays": int(facing.sum()), "points": len(points)}


def test_a_moved_light_is_traced_again_and_the_others_are_reused(scene):
    """With a cache, a second call where one of three lights moved traces that light's
    rays only, and gives what a call without the cache gives, bit for bit."""
    model, caster = bundled()["blinn_phong"], scene["caster"]
    points = scene["vertices"]
    normals = np.tile(np.float32([0, 0, 1]), (len(points), 1))
    lights = list(LIGHTS.values())
    cache = VisibilityCache()
    first_stats, again_stats, moved_stats = {}, {}, {}
    first = visibility(caster, model, points, normals, lights, VIEW, cache=cache,
                       stats=first_stats)
    again = visibility(caster, model, points, normals, lights, VIEW, cache=cache,
                       stats=again_stats)
    assert again_stats == {"reused": 3 * len(points), "points": 3 * len(points)}
    assert all(np.array_equal(first[i], again[i]) for i in first)
    moved = [lights[0], Light("SUN", 3.0, direction=(0.3, -0.15, -1.0), name="sun"), lights[2]]
    got = visibility(caster, model, points, normals, moved, VIEW, cache=cache,
                     stats=moved_stats)
    fresh_stats = {}
    fresh = visibility(caster, model, points, normals, moved, VIEW, stats=fresh_stats)
    assert moved_stats["reused"] == 2 * len(points)
    solo_stats = {}  # the moved light traced alone
    visibility(caster, model, points, normals, [moved[1]], VIEW, stats=solo_stats)
    assert moved_stats["rays"] == solo_stats["rays"] > 0
    assert moved_stats["rays"] < fresh_stats["rays"]
    assert sorted(got) == sorted(fresh) and all(np.array_equal(got[i], fresh[i]) for i in got)
    assert not np.array_equal(got[1], first[1])  # the sun's shadow did move


def test_the_cache_checks_points_parameters_and_casters_and_keeps_to_its_budget(scene):
    model, caster = bundled()["blinn_phong"], scene["caster"]
    points = scene["vertices"].copy()
    normals = np.tile(np.float32([0, 0, 1]), (len(points), 1))
    light = [LIGHTS["point"]]
    cache = VisibilityCache()
    visibility(caster, model, points, normals, light, VIEW, cache=cache)
    # other parameters whose term needs the same points reuse the entry (one per light, not
    # per value); a black look traced no point, so the next one traces again: both as fresh
    black = {"diffuse": (0.0, 0.0, 0.0), "specular": (0.0, 0.0, 0.0)}
    for params, reused in (({"shininess": 5.0}, True), (black, True), (None, True)):
        stats = {}
        got = visibility(caster, model, points, normals, light, VIEW, params, cache=cache,
                         stats=stats)
        assert ("reused" in stats) is reused, params
        fresh = visibility(caster, model, points, normals, light, VIEW, params)
        colors = [shade_points(model, points, normals, light, VIEW, params,
                               visibility=v).colors for v in (got, fresh)]
        np.testing.assert_array_equal(*colors)
    assert len(cache._entries) == 1
    dark = VisibilityCache()
    visibility(caster, model, points, normals, light, VIEW, black, cache=dark)
    stats = {}
    visibility(caster, model, points, normals, light, VIEW, cache=dark, stats=stats)
    assert "reused" not in stats and stats["rays"] > 0
    for changed in ({"points": points + np.float32([0, 0, 0.5])},
                    {"caster": RayCaster(scene["all_vertices"], scene["triangles"])}):
        stats = {}
        args = {"points": points, "params": None, "caster": caster, **changed}
        visibility(args["caster"], model, args["points"], normals, light, VIEW, args["params"],
                   cache=cache, stats=stats)
        assert "reused" not in stats and stats["rays"] > 0, changed
    # two lights' entries: each a float32 visibility and a bool mask of the traced points
    small = VisibilityCache(max_bytes=points.shape[0] * (4 + 1) * 2)
    visibility(caster, model, points, normals, list(LIGHTS.values()), VIEW, cache=small)
    assert small._bytes <= small.max_bytes and len(small._entries) == 2


def test_torus_shadows_itself():
    """A low sun across a torus: the far side of the hole is shadowed by the near side.
    Visibility per vertex equals an independent float64 brute force over all triangles."""
    positions, corner_verts, face_offsets, normals = primitives.torus(48, 16, 1.0, 0.35)
    triangles = triangulate(corner_verts, face_offsets)
    caster = RayCaster(positions, triangles)
    sun = Light("SUN", 3.0, direction=(-1.0, 0.0, -0.25))
    model = bundled()["lambert"]
    vis = visibility(caster, model, positions, normals, [sun])[0]
    to_sun = np.broadcast_to(-np.float32(sun.direction), positions.shape)
    t, _ = brute_force(positions, triangles, positions, to_sun, caster.min_distance, np.inf)
    facing = normals @ -np.float32(sun.direction) > 0
    expected = np.where(facing & np.isfinite(t), 0.0, 1.0)
    assert np.array_equal(vis, expected)
    # the self-shadow is there: facing the sun, on the inner side of the far half (x < 0)
    # of the ring, hidden by the near half
    hole_side = (positions[:, 0] < -0.3) & (np.hypot(positions[:, 0], positions[:, 1]) < 1.0)
    assert (facing & hole_side & (vis == 0)).sum() > 10
    shaded = shade_points(model, positions, normals, [sun], visibility={0: vis})
    assert np.all(shaded.colors[vis == 0] == 0)


@pytest.mark.parametrize("kind", ["point", "sun", "spot"])
@pytest.mark.parametrize("frequency", ["phong", "gouraud", "flat"])
def test_rasterizer_shadows_per_pixel_vertex_and_face(kind, frequency):
    """The rasterizer with a shadow caster: plane pixels inside the analytic shadow are
    exactly ambient (0 here) per pixel; vertices and faces, interpolated or constant, too,
    away from the shadow's edge; outside it every pixel is the classic image's."""
    from addon.core.camera import Camera
    from addon.core.meshes import Mesh
    from addon.core.raster import render
    from addon.core.shadows import caster_of

    plane, plane_corners, plane_offsets = primitives.grid(48, 8.0)
    sphere, corners, offsets, normals = primitives.uv_sphere(SEGMENTS, RINGS, RADIUS)
    meshes = [Mesh(plane, plane_corners, plane_offsets,
                   vertex_normals=np.broadcast_to(np.float32([0, 0, 1]), plane.shape)),
              Mesh(sphere + CENTRE.astype(np.float32), corners, offsets, vertex_normals=normals)]
    camera = Camera.look_at((0.0, -14.0, 14.0), (0.0, 0.0, 0.0), orthographic=True,
                            ortho_scale=9.0, resolution_x=64, resolution_y=64, clip_end=50.0)
    model, light = bundled()["lambert"], LIGHTS[kind]
    classic = render(meshes, camera, model, [light], frequency=frequency, buffers=True)
    shadowed = render(meshes, camera, model, [light], frequency=frequency, buffers=True,
                      shadow_caster=caster_of(meshes))
    on_plane = classic.mesh == 0
    points = classic.position[on_plane].astype(float)
    distance = segment_distance_to_centre(points, light)
    # a vertex or face color spreads over its faces: keep a face's size from the edge
    margin = {"phong": 0.02, "gouraud": 0.25, "flat": 0.2}[frequency]
    inscribed = RADIUS * math.cos(math.pi / SEGMENTS) * math.cos(math.pi / RINGS)
    inside = distance < inscribed - margin
    outside = distance > RADIUS + margin
    got, want = shadowed.image[on_plane], classic.image[on_plane]
    assert (inside & (want.max(axis=1) > 1e-3)).sum() > 20 and outside.sum() > 200
    assert np.all(got[inside] == 0)
    np.testing.assert_array_equal(got[outside], want[outside])
    # the sphere's own lit side is untouched (a convex mesh, no other caster above it)
    top = (classic.mesh == 1)
    np.testing.assert_array_equal(shadowed.image[top & (classic.image.max(axis=2) > 0.05)
                                                 & (classic.normal[..., 2] > 0.5)],
                                  classic.image[top & (classic.image.max(axis=2) > 0.05)
                                                & (classic.normal[..., 2] > 0.5)])


# -- the own-face rule on bent faces (non-planar quads, concave bumps) -------------------

def noisy_grid(count=24, size=4.0, amplitude=0.12, seed=3):
    """A grid of quads whose vertices are lifted by noise: no quad is planar (its centroid
    lies off both of its triangles) and the bumps shadow each other under a low light."""
    positions, corner_verts, face_offsets = primitives.grid(count, size)
    rng = np.random.default_rng(seed)
    positions = positions.copy()
    positions[:, 2] += rng.uniform(-amplitude, amplitude, len(positions)).astype(np.float32)
    return positions, corner_verts, face_offsets


def own_face_brute_force(positions, triangles, tri_face, origins, light, own):
    """(n,) bool blocked, float64, every triangle tested except the own faces' (own: per
    origin a set of face ids); hits beyond 1e-9 along the ray and before the light, no
    other tolerance."""
    a, b, c = (positions[triangles[:, k]].astype(np.float64) for k in range(3))
    e1, e2 = b - a, c - a
    blocked = np.zeros(len(origins), bool)
    for i, o in enumerate(origins.astype(np.float64)):
        if light.kind == "SUN":
            d, far = -np.asarray(light.direction, float), np.inf
        else:
            d = np.asarray(light.position, float) - o
            far = np.linalg.norm(d)
        d = d / np.linalg.norm(d)
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        with np.errstate(all="ignore"):
            s = o - a
            u = np.einsum("ij,ij->i", s, p) / det
            q = np.cross(s, e1)
            v = q @ d / det
            t = np.einsum("ij,ij->i", e2, q) / det
            hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t < far)
        hit &= ~np.isin(tri_face, list(own[i]))
        blocked[i] = hit.any()
    return blocked


BENT_LIGHTS = [Light("SUN", 3.0, direction=(-1.0, -0.4, -0.5), name="low sun"),
               Light("POINT", 800.0, position=(2.5, 1.0, 0.8), name="low point")]


@pytest.mark.parametrize("light", BENT_LIGHTS, ids=lambda light: light.name)
@pytest.mark.parametrize("where", ["faces", "vertices"])  # flat, Gouraud
def test_bent_faces_never_shadow_their_own_sample_point(light, where):
    """On a noisy grid, a point is in shadow exactly when a face other than its own (flat:
    the face itself; Gouraud: every face around the vertex) is in the way, by an
    independent float64 test. Without the rule about a third of the lit centroids were
    black: their own bent quad was in the way."""
    from addon.core import geometry
    from addon.core.shadows import caster_of, own_faces
    from addon.core.meshes import Mesh

    positions, corner_verts, face_offsets = noisy_grid()
    mesh = Mesh(positions, corner_verts, face_offsets, name="grid")
    caster = caster_of([mesh])
    triangles = triangulate(corner_verts, face_offsets)
    tri_face = np.repeat(np.arange(len(face_offsets) - 1), np.diff(face_offsets) - 2)
    if where == "faces":
        points = geometry.face_centroids(positions, corner_verts, face_offsets, np.float32)
        normals, _ = geometry.face_normals(positions, corner_verts, face_offsets, np.float32)
        own = own_faces(caster, "grid", face_offsets)
        owned = [{f} for f in range(len(points))]
    else:
        points = positions
        normals, _ = geometry.vertex_normals(positions, corner_verts, face_offsets)
        own = own_faces(caster, "grid", face_offsets, corner_verts,
                        samples=np.arange(len(positions)))
        face_of_corner = np.repeat(np.arange(len(face_offsets) - 1), np.diff(face_offsets))
        owned = [set() for _ in range(len(points))]
        for vertex, face in zip(corner_verts, face_of_corner):
            owned[vertex].add(face)
    model = bundled()["lambert"]
    vis = visibility(caster, model, points, normals, [light], own=own)[0]
    lit = light_term_nonzero(model, points, normals, light, View())
    expected = own_face_brute_force(positions, triangles, tri_face, points[lit], light,
                                    [owned[i] for i in np.flatnonzero(lit)])
    assert lit.sum() > 100
    assert 10 < expected.sum() < lit.sum() - 10  # real shadows among the bumps, and light
    np.testing.assert_array_equal(vis[lit] == 0, expected)
    # without the rule the rays hit their own faces: the test can tell the difference
    bare = visibility(caster, model, points, normals, [light])[0]
    if where == "faces":
        assert (bare[lit] == 0).sum() > expected.sum() + 20


def test_rasterizer_flat_cells_keep_the_own_face_rule():
    """The rasterizer's flat frequency on the noisy grid: a face's pixels are the classic
    color exactly when no other face is in the way of its centroid, and ambient (0) when
    one is (the caster from ``caster_of`` knows each mesh's faces by its name)."""
    from addon.core import geometry
    from addon.core.camera import Camera
    from addon.core.meshes import Mesh
    from addon.core.raster import render
    from addon.core.shadows import caster_of

    positions, corner_verts, face_offsets = noisy_grid()
    meshes = [Mesh(positions, corner_verts, face_offsets, name="grid")]
    camera = Camera.look_at((0.0, -6.0, 8.0), (0.0, 0.0, 0.0), orthographic=True,
                            ortho_scale=5.0, resolution_x=96, resolution_y=96, clip_end=50.0)
    model, light = bundled()["lambert"], BENT_LIGHTS[1]
    classic = render(meshes, camera, model, [light], frequency="flat", buffers=True)
    shadowed = render(meshes, camera, model, [light], frequency="flat",
                      shadow_caster=caster_of(meshes))
    centroids = geometry.face_centroids(positions, corner_verts, face_offsets, np.float32)
    triangles = triangulate(corner_verts, face_offsets)
    tri_face = np.repeat(np.arange(len(face_offsets) - 1), np.diff(face_offsets) - 2)
    seen = np.unique(classic.face[classic.mesh == 0])
    lit = [f for f in seen if classic.image[classic.face == f].max() > 0]
    blocked = own_face_brute_force(positions, triangles, tri_face, centroids[lit], light,
                                   [{f} for f in lit])
    assert len(lit) > 100 and 10 < blocked.sum() < len(lit) - 10
    for face, hidden in zip(lit, blocked):
        pixels = classic.face == face
        if hidden:
            assert np.all(shadowed[pixels] == 0)
        else:
            np.testing.assert_array_equal(shadowed[pixels], classic.image[pixels])
