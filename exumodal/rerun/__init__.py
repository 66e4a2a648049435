"""exumodal in Rerun: plots of a run, its 3-D scene, animated mode shapes, default blueprints.

- :mod:`.streams`: files, the ``time`` timeline, checked entity paths, the default blueprint;
- :mod:`.names`: names as entity-path parts (the coordinates' names: :func:`exumodal.linearize.coordinate_names`);
- :mod:`.plots`: time series (one multi-scalar entity per group);
- :mod:`.scene`: the 3-D scene evaluated by Exudyn;
- :mod:`.modes`: animated mode shapes;
- :mod:`.runs`: a transient logged block by block;
- :mod:`.sweeps`: a parameter sweep (root locus, Campbell diagram, stability map);
- :mod:`.frequency`: a frequency response (Bode views, peaks) and a loop's sensitivity (zones, Nyquist);
- :mod:`.blueprints`: the default views.
"""

from ..linearize import coordinate_names
from .frequency import log_frequency_response, log_sensitivity
from .modes import log_modes
from .runs import RunLog
from .scene import Scene
from .streams import APPLICATION_ID, add_views, disabled, entity_path, open_file, recording_stream, rerun_enabled, time_column
from .sweeps import log_sweep

__all__ = [
    "APPLICATION_ID",
    "RunLog",
    "Scene",
    "add_views",
    "coordinate_names",
    "disabled",
    "entity_path",
    "log_frequency_response",
    "log_modes",
    "log_sensitivity",
    "log_sweep",
    "open_file",
    "recording_stream",
    "rerun_enabled",
    "time_column",
]
