"""A Blender camera in numpy (lens, sensor fit, shift, orthographic scale, clipping): its view
plane, the world -> pixel projection the software rasterizer uses, and rays through pixels."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lighting import View

SENSOR_FITS = ("AUTO", "HORIZONTAL", "VERTICAL")


@dataclass
class Camera:
    """A camera in Blender's terms.

    world_from_camera : (4, 4) rigid transform; the camera looks down its local -Z with +Y
        up (Blender's ``matrix_world`` with its scale removed).
    orthographic : False for Blender's 'PERSP', True for 'ORTHO'.
    lens : focal length in mm; sensor_width, sensor_height in mm; sensor_fit 'AUTO' (the
        sensor width spans the larger image side), 'HORIZONTAL' (sensor_width spans the
        width) or 'VERTICAL' (sensor_height spans the height).
    ortho_scale : the orthographic view's extent in metres along the fitted side.
    shift_x, shift_y : lens shift in units of the fitted side's extent (Blender's).
    clip_start, clip_end : near and far clip depths along the view axis, metres.
    resolution_x, resolution_y : image size in pixels (after Blender's percentage).
    pixel_aspect_x, pixel_aspect_y : Blender's pixel aspect.
    """

    world_from_camera: np.ndarray = field(default_factory=lambda: np.eye(4))
    orthographic: bool = False
    lens: float = 50.0
    sensor_width: float = 36.0
    sensor_height: float = 24.0
    sensor_fit: str = "AUTO"
    ortho_scale: float = 6.0
    shift_x: float = 0.0
    shift_y: float = 0.0
    clip_start: float = 0.1
    clip_end: float = 100.0
    resolution_x: int = 1920
    resolution_y: int = 1080
    pixel_aspect_x: float = 1.0
    pixel_aspect_y: float = 1.0

    def __post_init__(self):
        m = np.array(self.world_from_camera, dtype=np.float64)
        if m.shape == (3, 4):
            m = np.vstack([m, [0.0, 0.0, 0.0, 1.0]])
        if m.shape != (4, 4) or not np.isfinite(m).all():
            raise ValueError(f"world_from_camera must be a finite 4x4 matrix; got shape {m.shape}")
        self.world_from_camera = m
        if self.sensor_fit not in SENSOR_FITS:
            raise ValueError(f"sensor_fit must be one of {', '.join(SENSOR_FITS)}; "
                             f"got {self.sensor_fit!r}")
        self.resolution_x, self.resolution_y = int(self.resolution_x), int(self.resolution_y)
        if self.resolution_x < 1 or self.resolution_y < 1:
            raise ValueError("resolution must be at least 1 x 1")
        if not 0 < self.clip_start < self.clip_end:
            raise ValueError("need 0 < clip_start < clip_end")
        if (self.ortho_scale if self.orthographic else self.lens) <= 0:
            raise ValueError("lens and ortho_scale must be positive")

    @classmethod
    def from_position_rotation(cls, position, rotation, **options) -> "Camera":
        """From a position (3,) and a 3x3 rotation whose columns are the camera's X, Y, Z axes."""
        m = np.eye(4)
        m[:3, :3] = np.asarray(rotation, dtype=np.float64)
        m[:3, 3] = np.asarray(position, dtype=np.float64)
        return cls(world_from_camera=m, **options)

    @classmethod
    def look_at(cls, position, target, up=(0.0, 0.0, 1.0), **options) -> "Camera":
        """A camera at ``position`` looking at ``target`` with ``up`` kept upwards on screen."""
        position = np.asarray(position, dtype=np.float64)
        back = position - np.asarray(target, dtype=np.float64)  # the camera's +Z
        back /= np.linalg.norm(back)
        right = np.cross(np.asarray(up, dtype=np.float64), back)
        if np.linalg.norm(right) < 1e-12:  # looking along ``up``: any right will do
            right = np.cross((0.0, 1.0, 0.0), back)
        right /= np.linalg.norm(right)
        return cls.from_position_rotation(position, np.stack([right, np.cross(back, right), back], 1),
                                          **options)

    @property
    def position(self) -> np.ndarray:
        return self.world_from_camera[:3, 3].copy()

    @property
    def rotation(self) -> np.ndarray:
        return self.world_from_camera[:3, :3].copy()

    @property
    def forward(self) -> np.ndarray:
        """(3,) unit world direction the camera looks along (its -Z axis)."""
        z = self.world_from_camera[:3, 2]
        return -z / np.linalg.norm(z)

    def view(self) -> View:
        """The View the shading models need (the eye, or the orthographic direction)."""
        if self.orthographic:
            return View(position=tuple(float(c) for c in self.position),
                        direction=tuple(float(c) for c in self.forward), orthographic=True)
        return View(position=tuple(float(c) for c in self.position),
                    direction=tuple(float(c) for c in self.forward))

    def view_plane(self):
        """(left, right, bottom, top) of the image in camera space: at depth 1 for a
        perspective camera (so tangents of the half angles), in metres for orthographic.

        This is Blender's ``BKE_camera_params_compute_viewplane`` (and Cycles'
        ``blender_camera_viewplane``): the fitted side spans sensor / lens (or ortho_scale),
        the other side follows the pixel aspect, and shift moves the plane by shift times
        the fitted side's extent.
        """
        width = self.resolution_x * self.pixel_aspect_x
        height = self.resolution_y * self.pixel_aspect_y
        fit = self.sensor_fit
        if fit == "AUTO":
            fit = "HORIZONTAL" if width >= height else "VERTICAL"
        if self.orthographic:
            extent = self.ortho_scale
        else:
            sensor = self.sensor_height if self.sensor_fit == "VERTICAL" else self.sensor_width
            extent = sensor / self.lens
        if fit == "HORIZONTAL":
            half_x, half_y = extent / 2, extent / 2 * height / width
        else:
            half_x, half_y = extent / 2 * width / height, extent / 2
        dx, dy = self.shift_x * extent, self.shift_y * extent
        return (-half_x + dx, half_x + dx, -half_y + dy, half_y + dy)

    def camera_from_world(self, points) -> np.ndarray:
        """(n, 3) float64 camera-space points (x right, y up, -z forward)."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        with np.errstate(invalid="ignore", over="ignore"):
            return (points - self.world_from_camera[:3, 3]) @ self.world_from_camera[:3, :3]

    def project(self, points):
        """World points -> (x, y, depth): pixel coordinates (x right, y down from the top
        edge; a pixel's centre is at i + 0.5, j + 0.5) and the depth along the view axis."""
        return self.pixels_from_camera(self.camera_from_world(points))

    def pixels_from_camera(self, camera_points):
        """Camera-space points (n, 3) -> (x, y, depth), as ``project``."""
        depth = -camera_points[:, 2]
        if self.orthographic:
            u, v = camera_points[:, 0], camera_points[:, 1]
        else:
            with np.errstate(all="ignore"):
                u, v = camera_points[:, 0] / depth, camera_points[:, 1] / depth
        left, right, bottom, top = self.view_plane()
        x = (u - left) * (self.resolution_x / (right - left))
        y = (top - v) * (self.resolution_y / (top - bottom))
        return x, y, depth

    def pixel_rays(self):
        """Rays through every pixel centre: origins and unit directions, (h, w, 3) float64,
        row 0 at the top. Origins are on the near plane, as Cycles starts its rays."""
        left, right, bottom, top = self.view_plane()
        h, w = self.resolution_y, self.resolution_x
        u = left + (np.arange(w) + 0.5) * ((right - left) / w)
        v = top - (np.arange(h) + 0.5) * ((top - bottom) / h)
        uu, vv = np.meshgrid(u, v)
        rotation, eye = self.world_from_camera[:3, :3], self.world_from_camera[:3, 3]
        if self.orthographic:
            local = np.stack([uu, vv, np.full_like(uu, -self.clip_start)], -1)
            directions = np.broadcast_to(self.forward, local.shape).copy()
        else:
            local = np.stack([uu, vv, -np.ones_like(uu)], -1) * self.clip_start
            directions = local @ rotation.T
            directions /= np.linalg.norm(directions, axis=-1, keepdims=True)
        return local @ rotation.T + eye, directions
