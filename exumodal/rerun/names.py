"""Names as parts of Rerun's entity paths (a coordinate's name: :func:`exumodal.linearize.coordinate_names`)."""

import re

import rerun as rr


def path_part(name):
    """``name`` as one part of a Rerun entity path: escaped where Rerun needs it (spaces, slashes)."""
    return rr.escape_entity_path_part(re.sub(r"\s+", "_", str(name).strip()) or "_")
