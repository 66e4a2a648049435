"""Default views: a run's 3-D scene beside its plots, and a view per animated mode."""

import math

import numpy as np
import rerun as rr
import rerun.blueprint as rrb


def camera(scene):
    """Eye controls looking at the whole scene: from above-front when gravity says where "up" is, else along -z with y up (Exudyn's default view)."""
    if scene.up is not None:
        up = scene.up
        side = np.cross(up, [0.0, 0.0, 1.0] if abs(up[2]) < 0.9 else [1.0, 0.0, 0.0])
        side /= np.linalg.norm(side)
        front = np.cross(side, up)
        direction, distance = 1.0 * side - 1.6 * front + 0.7 * up, 1.7
    else:
        up, direction, distance = np.array([0.0, 1.0, 0.0]), np.array([0.25, 0.35, 1.6]), 1.2
    position = scene.center + distance * scene.size * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=position, look_target=scene.center, eye_up=up)


def log_view_coordinates(stream, path, scene):
    """Tell the viewer which axis is up (Exudyn's axes as they are, right-handed)."""
    up = scene.up if scene.up is not None else np.array([0.0, 1.0, 0.0])
    axis = int(np.argmax(np.abs(up)))
    coordinates = {
        (0, True): rr.ViewCoordinates.RIGHT_HAND_X_UP, (0, False): rr.ViewCoordinates.RIGHT_HAND_X_DOWN,
        (1, True): rr.ViewCoordinates.RIGHT_HAND_Y_UP, (1, False): rr.ViewCoordinates.RIGHT_HAND_Y_DOWN,
        (2, True): rr.ViewCoordinates.RIGHT_HAND_Z_UP, (2, False): rr.ViewCoordinates.RIGHT_HAND_Z_DOWN,
    }[(axis, bool(up[axis] > 0))]
    stream.log(path, coordinates, static=True)


def scene_view(origin, scene, name, contents="$origin/**"):
    """A 3-D view of a scene logged under ``origin``."""
    return rrb.Spatial3DView(origin=f"/{origin}", contents=contents, name=name, eye_controls=camera(scene), line_grid=rrb.LineGrid3D(visible=False))


def run_layout(entity, scene, plots):
    """A run: its 3-D scene (if it has one) on the left, its plots stacked on the right."""
    plots = rrb.Vertical(*plots)
    if scene is None:
        return rrb.Vertical(plots, name=entity)
    return rrb.Horizontal(scene_view(f"{entity}/scene", scene, f"{entity}: 3-D"), plots, column_shares=[3, 2], name=entity)


def modes_layout(entity, scene, titles):
    """One 3-D view per animated mode (its shape over the undeformed ghost), and the table of the modes."""
    views = [
        scene_view(entity, scene, title, contents=["$origin/undeformed/**", f"$origin/mode{number}/**"])
        for number, title in titles
    ]
    table = rrb.TextDocumentView(origin=f"/{entity}/table", name=f"{entity}: modes")
    if scene.is_empty:  # nothing to draw: the table alone
        return rrb.Vertical(table, name=entity)
    # columns for panes about 1.3-1.5 times as wide as high in a 16:10 window (Rerun's own choice for four modes, one
    # row, cropped a beam's root and tip: a camera's vertical field of view is fixed)
    columns = min(len(views), math.ceil(math.sqrt(1.25 * len(views))))
    return rrb.Vertical(rrb.Grid(*views, grid_columns=columns), table, row_shares=[4, 1], name=entity)
