"""Meshes and line strips for Rerun: Exudyn's graphics as triangle meshes, inertia boxes, strips of sampled points."""

import exudyn.graphics
import numpy as np
import pyarrow as pa
from rerun.components import LineStrip3DBatch
from rerun.encodings import Vec3DBatch

#: the colour of a body without graphics of its own (RGBA 0-255)
BODY_COLOR = (120, 150, 190, 255)


def inertia_box(mass, inertia, center, size, color=BODY_COLOR):
    """The uniform box with this mass and inertia about its centre (principal axes), as a mesh; a small cube if there is none."""
    inertia = np.asarray(inertia, dtype=float)
    axes, edges = np.eye(3), np.full(3, 0.04 * size)
    if mass > 0 and inertia.shape == (3, 3) and np.trace(inertia) > 0:
        moments, axes = np.linalg.eigh(inertia)
        # I_x = m (b^2 + c^2) / 12, ...: edge^2 = 6 (I_y + I_z - I_x) / m
        edges = np.sqrt(np.maximum(6.0 * (moments.sum() - 2.0 * moments) / mass, (0.01 * size) ** 2))
    vertices, triangles, normals, colors = graphics_mesh([exudyn.graphics.Brick(centerPoint=[0.0, 0.0, 0.0], size=list(edges), color=list(np.array(color) / 255))])
    return vertices @ axes.T + np.asarray(center), triangles, normals @ axes.T, colors


def graphics_mesh(graphics, color=BODY_COLOR):
    """Vertices, triangles, vertex normals, vertex colours (RGBA 0-255) of the triangle lists in an Exudyn graphics data list."""
    parts = [item for item in graphics or () if isinstance(item, dict) and item.get("type") == "TriangleList"]
    vertices, triangles, normals, colors, offset = [], [], [], [], 0
    for item in parts:
        points, trigs = exudyn.graphics.ToPointsAndTrigs(item)
        points = np.asarray(points, dtype=float).reshape(-1, 3)
        trigs = np.asarray(trigs, dtype=int).reshape(-1, 3)
        vertices.append(points)
        triangles.append(trigs + offset)
        given = np.asarray(item.get("normals", []), dtype=float).reshape(-1, 3)
        normals.append(given if len(given) == len(points) else vertex_normals(points, trigs))
        rgba = np.asarray(item.get("colors", []), dtype=float).reshape(-1, 4)
        if len(rgba) != len(points):
            rgba = np.tile(np.array(color) / 255.0, (len(points), 1))
        colors.append(np.clip(np.round(rgba * 255), 0, 255).astype(np.uint8))
        offset += len(points)
    if not parts:
        return None
    return np.concatenate(vertices), np.concatenate(triangles), np.concatenate(normals), np.concatenate(colors)


def vertex_normals(points, triangles):
    """Area-weighted vertex normals of a triangle mesh (for lighting)."""
    normals = np.zeros_like(points)
    faces = np.cross(points[triangles[:, 1]] - points[triangles[:, 0]], points[triangles[:, 2]] - points[triangles[:, 0]])
    for k in range(3):
        np.add.at(normals, triangles[:, k], faces)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)


def line_strips(points, length):
    """Consecutive strips of ``length`` points each as Rerun's LineStrip3D arrow array (offsets computed at once, not per strip)."""
    offsets = np.arange(0, len(points) + 1, length, dtype=np.int32)
    # Rerun stores 32-bit positions: beyond their range (a diverged run) show the largest value instead of overflowing
    limit = np.finfo(np.float32).max
    inner = Vec3DBatch(np.clip(points, -limit, limit)).as_arrow_array()
    return pa.ListArray.from_arrays(offsets, inner, type=LineStrip3DBatch._ARROW_DATATYPE)
