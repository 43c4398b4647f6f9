"""Rendering the garment, the mannequin and the floor with Taichi GGUI, off-screen or in a window.

One :class:`SceneRenderer` owns one GGUI window (hidden for off-screen frames), the Taichi
fields that feed it and an :class:`~app.render.camera.OrbitCamera`. Taichi 1.7.4 allows several
GGUI windows in one process (tested with lavapipe), so each renderer simply has its own; call
:meth:`SceneRenderer.close` (or use it as a context manager) to release the window.

Garment buffers (GGUI vertex and index buffers held as numpy arrays, see
:mod:`app.render.ggui` for why not Taichi fields) are allocated once per vertex/triangle count
and refilled in place each frame; they are re-allocated only when a count changes. Shading is
GGUI's Lambertian model (ambient plus point lights, no shadows); the garment is drawn
two-sided so that its inside is lit where it shows (open necklines, hems, back faces).

Images returned are OpenCV BGR uint8 arrays of shape (height, width, 3), row 0 at the top.
"""

from __future__ import annotations

import contextlib
import os
import tempfile

import numpy as np
import taichi as ti
import trimesh

from app.render import ggui
from app.render.camera import OrbitCamera
from app.render.colors import Legend
from app.render.vulkan import open_window

BODY_COLOR = (0.74, 0.74, 0.73)
"""Neutral light grey of the mannequin (RGB)."""
FLOOR_COLORS = ((0.90, 0.89, 0.86), (0.84, 0.83, 0.80))
"""The two tones of the floor's subtle checkerboard (RGB)."""
FLOOR_TILE = 0.5
"""Floor tile size [m]."""
FLOOR_HALF_SIZE = 8.0
"""Half the side of the square floor [m]."""
BACKGROUND_TOP = (0.93, 0.94, 0.96)
BACKGROUND_BOTTOM = (0.78, 0.80, 0.84)
"""Background vertical gradient, top and bottom (RGB)."""
AMBIENT = (0.30, 0.30, 0.31)
KEY_LIGHT = (0.62, 0.61, 0.59)
FILL_LIGHT = (0.24, 0.25, 0.27)
"""Light colours: ambient, key (upper left of the camera), fill (right of the camera)."""
SEAM_COLOR = (0.08, 0.08, 0.08)
"""Default colour of seam lines (RGB)."""

_LEVELS = ("trace", "debug", "info", "warn", "error", "critical")


@contextlib.contextmanager
def quiet_taichi():
    """Raise Taichi's log level to ``error`` for the block, then restore it.

    GGUI logs a line per frame read back at ``info`` level and, when Taichi's own helpers
    compile under the f64 default, f32 precision warnings; neither says anything about our data.
    """
    from taichi._lib import core as ti_core

    current = next((lvl for lvl in _LEVELS if ti_core.logging_effective(lvl)), "warn")
    ti.set_logging_level("error")
    try:
        yield
    finally:
        ti.set_logging_level(current)


def vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals.

    Parameters
    ----------
    vertices : (n, 3) float
        Positions [m].
    triangles : (m, 3) int
        Vertex indices per triangle.

    Returns
    -------
    (n, 3) float32
        Unit normals; vertices on no (or only degenerate) triangles get (0, 1, 0).
    """
    v = np.asarray(vertices, dtype=np.float64)
    t = np.asarray(triangles, dtype=np.int64)
    n = len(v)
    face = np.cross(v[t[:, 1]] - v[t[:, 0]], v[t[:, 2]] - v[t[:, 0]])
    idx = t.ravel()
    out = np.stack([np.bincount(idx, np.repeat(face[:, c], 3), minlength=n) for c in range(3)], -1)
    length = np.linalg.norm(out, axis=1)
    ok = length > 1e-20
    out[ok] /= length[ok, None]
    out[~ok] = (0.0, 1.0, 0.0)
    return out.astype(np.float32)


def _check_mesh(vertices, triangles, colors=None):
    v = np.asarray(vertices)
    t = np.asarray(triangles)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise ValueError(f"vertices must have shape (n, 3) with n > 0, got {v.shape}")
    if t.ndim != 2 or t.shape[1] != 3 or len(t) == 0:
        raise ValueError(f"triangles must have shape (m, 3) with m > 0, got {t.shape}")
    if t.min() < 0 or t.max() >= len(v):
        raise ValueError(f"triangle indices must lie in [0, {len(v)})")
    if colors is not None:
        c = np.asarray(colors)
        if c.shape != v.shape:
            raise ValueError(f"colors must have shape {v.shape}, got {c.shape}")
    return v, t


class MeshBuffers:
    """A GGUI vertex buffer and index buffer for one mesh, allocated per size, reused per frame.

    Attributes
    ----------
    vbo : (n, 12) float32
        GGUI vertex buffer (see :mod:`app.render.ggui`).
    indices : (3 m,) int32
        Flattened triangles.
    allocations : int
        How many times the buffers were (re-)allocated (tests check it stays 1).
    """

    def __init__(self) -> None:
        self.vbo = ggui.vertex_buffer(0)
        self.indices = np.zeros(0, dtype=np.int32)
        self.vertex_count = 0
        self.triangle_count = 0
        self.allocations = 0
        self._triangles: np.ndarray | None = None

    def upload(self, vertices: np.ndarray, triangles: np.ndarray,
               colors: np.ndarray | None = None, normals: np.ndarray | None = None) -> None:
        """Copy a mesh in, allocating buffers only when the counts change.

        Parameters
        ----------
        vertices : (n, 3) float
            Positions [m].
        triangles : (m, 3) int
            Vertex indices.
        colors : (n, 3) float, optional
            RGB in [0, 1].
        normals : (n, 3) float, optional
            Computed from the mesh when omitted.
        """
        v, t = _check_mesh(vertices, triangles, colors)
        n, m = len(v), len(t)
        if n != self.vertex_count or m != self.triangle_count:
            self.vbo = ggui.vertex_buffer(n)
            self.indices = np.zeros(3 * m, dtype=np.int32)
            self.vertex_count, self.triangle_count = n, m
            self.allocations += 1
            self._triangles = None
        if self._triangles is None or not np.array_equal(self._triangles, t):
            self._triangles = np.array(t, dtype=np.int32)
            self.indices[:] = self._triangles.ravel()
        if normals is None:
            normals = vertex_normals(v, t)
        ggui.fill_vertex_buffer(self.vbo, v, normals, colors)


def floor_mesh(center_xz: tuple[float, float], *, half_size: float = FLOOR_HALF_SIZE,
               tile: float = FLOOR_TILE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A square checkerboard floor at y = 0, each tile with its own four vertices.

    Returns
    -------
    vertices : (4 k, 3) float32
        Corner positions [m].
    triangles : (2 k, 3) int32
        Counter-clockwise seen from above (normals +Y).
    colors : (4 k, 3) float32
        One of :data:`FLOOR_COLORS` per tile.
    """
    count = max(1, int(round(2 * half_size / tile)))
    edges = np.linspace(-half_size, half_size, count + 1)
    i, j = np.meshgrid(np.arange(count), np.arange(count), indexing="ij")
    i, j = i.ravel(), j.ravel()
    x0, x1, z0, z1 = edges[i], edges[i + 1], edges[j], edges[j + 1]
    corners = np.stack([np.stack([x0, np.zeros_like(x0), z0], -1),
                        np.stack([x0, np.zeros_like(x0), z1], -1),
                        np.stack([x1, np.zeros_like(x0), z1], -1),
                        np.stack([x1, np.zeros_like(x0), z0], -1)], 1)
    corners[..., 0] += center_xz[0]
    corners[..., 2] += center_xz[1]
    base = 4 * np.arange(len(i))[:, None]
    tris = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]]).astype(np.int32)
    tone = np.asarray(FLOOR_COLORS, dtype=np.float32)[(i + j) % 2]
    return (corners.reshape(-1, 3).astype(np.float32), tris,
            np.repeat(tone, 4, axis=0))

#: The mannequin is drawn this far inside its surface (only in pictures; collisions use the
#: real one) [m].
BODY_INSET = 0.005


class SceneRenderer:
    """Draws a garment over a mannequin and a floor, with GGUI, into BGR frames.

    Parameters
    ----------
    width, height : int
        Frame size [px].
    body : trimesh.Trimesh, optional
        The mannequin (Y up, facing +Z) [m]; drawn light grey. The camera frames it.
    floor : bool
        Draw a checkerboard floor at y = 0.
    show_window : bool
        Open a visible window (the viewer) instead of a hidden one.
    title : str
        Window title.
    gradient : bool
        Soft vertical gradient background (a pre-packed image handed to GGUI, no per-frame
        conversion) rather than a plain light colour.

    Attributes
    ----------
    camera : OrbitCamera
        The camera used by the next frame; move it freely between frames.
    window : taichi.ui.Window
    """

    def __init__(self, width: int = 1280, height: int = 720, *,
                 body: trimesh.Trimesh | None = None, floor: bool = True,
                 show_window: bool = False, title: str = "drapesim",
                 gradient: bool = True) -> None:
        self.width, self.height = int(width), int(height)
        if self.width < 16 or self.height < 16:
            raise ValueError(f"frame size {width}x{height} is too small")
        self.window = open_window(title, (self.width, self.height), show_window=show_window)
        self.canvas = self.window.get_canvas()
        self.scene = self.window.get_scene()
        self.camera = OrbitCamera(aspect=self.width / self.height)
        self._ti_camera = ti.ui.Camera()
        self.garment = MeshBuffers()
        self._body: MeshBuffers | None = None
        self._floor: MeshBuffers | None = None
        self._floor_on = bool(floor)
        self._seams = None
        self._background = None
        if gradient:
            self._make_gradient()
        self.set_body(body)

    # -- set-up -------------------------------------------------------------------------------
    def _make_gradient(self) -> None:
        rows = np.linspace(0.0, 1.0, self.height)[None, :, None]
        top, bottom = np.asarray(BACKGROUND_TOP), np.asarray(BACKGROUND_BOTTOM)
        gradient = bottom + (top - bottom) * rows  # GGUI rows start at the bottom
        self._background = ggui.pack_rgba(np.broadcast_to(gradient, (self.width, self.height, 3)))

    def set_body(self, body: trimesh.Trimesh | None) -> None:
        """Replace the mannequin (or remove it with ``None``) and frame the camera on it."""
        if body is None:
            self._body = None
            self._make_floor((0.0, 0.0))
            return
        v = np.asarray(body.vertices, dtype=np.float64)
        n = np.asarray(body.vertex_normals, dtype=np.float64)
        self._body = MeshBuffers()
        # Drawn BODY_INSET inside its surface: cloth resting on the body lies a thickness off it
        # at its particles, but its flat triangles cut the curved body between them (by
        # L²/8R: 2 mm for 3 cm triangles over the bust), which showed as grey holes.
        self._body.upload(v - BODY_INSET * n, np.asarray(body.faces), normals=n)
        lo, hi = v.min(0), v.max(0)
        self._make_floor((0.5 * (lo[0] + hi[0]), 0.5 * (lo[2] + hi[2])))
        self.frame_bounds(lo, hi)

    @property
    def body_buffers(self) -> MeshBuffers | None:
        """The mannequin's GGUI buffers (None: no body).

        Assigning buffers obtained here after an earlier :meth:`set_body` switches bodies
        without uploading them again: comparisons draw several runs, each on its own body,
        with one window (in Taichi 1.7.4 with lavapipe, destroying the second of two open GGUI
        windows crashes the process, so one window per run is not an option).
        """
        return self._body

    @body_buffers.setter
    def body_buffers(self, buffers: MeshBuffers | None) -> None:
        self._body = buffers

    def _make_floor(self, center_xz) -> None:
        if not self._floor_on:
            self._floor = None
            return
        v, t, c = floor_mesh(center_xz)
        self._floor = MeshBuffers()
        self._floor.upload(v, t, colors=c, normals=np.tile(np.float32([0, 1, 0]), (len(v), 1)))

    def frame_bounds(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Aim the camera at the box [lo, hi] [m] (body and garment), keeping its azimuth.

        Parameters
        ----------
        lo, hi : (3,) float
            Box corners [m].
        """
        self.camera.frame_bounds(lo, hi)

    # -- drawing ------------------------------------------------------------------------------
    def _lights(self) -> list[tuple[tuple[float, ...], tuple[float, float, float]]]:
        right, up, back = self.camera.basis()
        t = np.asarray(self.camera.target)
        d = max(self.camera.distance, 1.0)
        key = t + d * (1.0 * back + 0.9 * up - 0.7 * right)
        fill = t + d * (0.7 * back + 0.1 * up + 1.0 * right)
        return [(tuple(float(c) for c in key), KEY_LIGHT),
                (tuple(float(c) for c in fill), FILL_LIGHT)]

    def draw(self, vertices: np.ndarray, triangles: np.ndarray, colors: np.ndarray, *,
             show_body: bool = True, seam_lines: np.ndarray | None = None,
             seam_color: tuple[float, float, float] = SEAM_COLOR) -> None:
        """Declare one frame on the window's canvas (without reading it back).

        The viewer calls this and then ``window.show()``; :meth:`render` reads the frame back.
        Parameters are those of :meth:`render`.
        """
        self.garment.upload(vertices, triangles, colors)
        with quiet_taichi():
            if self._background is not None:
                ggui.set_background(self.canvas, self._background)
            else:
                self.canvas.set_background_color(BACKGROUND_TOP)
            self.camera.apply(self._ti_camera)
            self.scene.set_camera(self._ti_camera)
            self.scene.ambient_light(AMBIENT)
            for pos, color in self._lights():
                self.scene.point_light(pos, color)
            if self._floor is not None:
                f = self._floor
                ggui.submit_mesh(self.scene, f.vbo, f.indices, per_vertex_color=True)
            if show_body and self._body is not None:
                b = self._body
                ggui.submit_mesh(self.scene, b.vbo, b.indices, color=BODY_COLOR)
            g = self.garment
            ggui.submit_mesh(self.scene, g.vbo, g.indices, per_vertex_color=True,
                             two_sided=True)
            if seam_lines is not None and len(seam_lines):
                self._draw_seams(seam_lines, seam_color)
            self.canvas.scene(self.scene)

    def _draw_seams(self, seam_lines: np.ndarray, color) -> None:
        s = np.asarray(seam_lines, dtype=np.float32)
        if s.ndim != 3 or s.shape[1:] != (2, 3):
            raise ValueError(f"seam_lines must have shape (k, 2, 3), got {s.shape}")
        if self._seams is None or len(self._seams) != 2 * len(s):
            self._seams = ggui.vertex_buffer(2 * len(s))
        ggui.fill_vertex_buffer(self._seams, s.reshape(-1, 3))
        ggui.submit_lines(self.scene, self._seams, max(1.0, 2.0 * self.height / 720.0), color)

    def read_frame(self) -> np.ndarray:
        """Read the declared frame back as BGR uint8 of shape (height, width, 3)."""
        with quiet_taichi():
            rgba = self.window.get_image_buffer_as_numpy()  # (width, height, 4), rows bottom-up
        rgb = np.transpose(rgba[:, ::-1, :3], (1, 0, 2))[..., ::-1]
        return np.ascontiguousarray(np.clip(rgb * 255.0 + 0.5, 0, 255).astype(np.uint8))

    def render(self, vertices: np.ndarray, triangles: np.ndarray, colors: np.ndarray, *,
               show_body: bool = True, seam_lines: np.ndarray | None = None,
               legend: Legend | None = None,
               seam_color: tuple[float, float, float] = SEAM_COLOR) -> np.ndarray:
        """Render one frame.

        Parameters
        ----------
        vertices : (n, 3) float
            Garment positions [m].
        triangles : (m, 3) int
            Garment triangles (vertex indices).
        colors : (n, 3) float
            Garment RGB per vertex in [0, 1].
        show_body : bool
            Draw the mannequin.
        seam_lines : (k, 2, 3) float, optional
            Segments to draw as lines [m] (e.g. open seams, end points of each pair).
        legend : Legend, optional
            Colour bar drawn into the image (strain colouring).
        seam_color : (3,) float
            RGB of the seam lines.

        Returns
        -------
        (height, width, 3) uint8
            The frame in OpenCV BGR order.
        """
        self.draw(vertices, triangles, colors, show_body=show_body, seam_lines=seam_lines,
                  seam_color=seam_color)
        bgr = self.read_frame()
        if legend is not None:
            legend.draw(bgr)
        return bgr

    def close(self) -> None:
        """Destroy the window (the renderer cannot be used afterwards).

        Dear ImGui (GGUI's panel library) writes ``imgui.ini`` into the working directory when
        its window is destroyed; the destruction runs from the temporary folder instead, so no
        stray file lands where the user ran the command.
        """
        if self.window is None:
            return
        here = os.getcwd()
        try:
            os.chdir(tempfile.gettempdir())
            self.window.destroy()
        finally:
            os.chdir(here)
            self.window = None

    def __enter__(self) -> SceneRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
