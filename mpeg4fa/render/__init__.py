"""Preview renderer: a 2-D face of MPEG-4 feature points that the FAPs deform (spec_notes.md, "Face renderer").

Geometry, importable without Pillow (the geometry tests measure these):

- :func:`face_model` - the neutral face (``render/data/neutral_face.csv``) and its FAPU;
- :func:`low_level_faps` - a table's frames as low-level FAP vectors (FAP 1 / FAP 2 written out through
  the interop tables); :func:`deform` - one vector -> a :class:`Pose`;
- :func:`face_contours` - a pose's smooth curves (:class:`Contours`), :func:`polygon_area`.

Pictures, with the ``render`` extra: ``render.draw`` (``draw_pose``), ``render.animate`` (``png_bytes``,
``gif_bytes``, ``apng_bytes``, ``mp4_bytes``) and ``render.sheet`` (``contact_sheet``).
"""

from .contours import Contours, face_contours, polygon_area, spline
from .deform import Pose, deform, fap_vector, low_level_faps
from .model import FaceModel, face_model

__all__ = [
    "Contours",
    "FaceModel",
    "Pose",
    "deform",
    "face_contours",
    "face_model",
    "fap_vector",
    "low_level_faps",
    "polygon_area",
    "spline",
]
