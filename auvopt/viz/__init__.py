"""Interactive 3D views in the browser (plotly): :func:`figure`, :func:`to_html`,
:func:`read_view_inputs` (the files of ``auvopt view``)."""

from auvopt.viz.inputs import ViewInputError, ViewInputs, read_view_inputs
from auvopt.viz.scene3d import figure, to_html, waypoint_labels

__all__ = [
    "ViewInputError",
    "ViewInputs",
    "figure",
    "read_view_inputs",
    "to_html",
    "waypoint_labels",
]
