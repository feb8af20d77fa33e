"""spair for Python: robots that notice when a skill goes wrong.

numpy arrays in and out for spair's sticky HDP-VAR-HMM segmentation
(:func:`segment`), the IMP log-likelihood anomaly monitor (:class:`Monitor`),
the per-type HMM anomaly diagnoser (:class:`Diagnoser`), joint-space DMPs
(:class:`Dmp`) and URDF kinematics (:class:`Robot`, :class:`Chain`). Model
files are the ones the ``spair`` command line reads and writes. Every error
is a :class:`SpairError` (one subclass per library module) carrying the
library's message.
"""

from ._spair import (
    Alarm,
    Chain,
    Diagnoser,
    DiagnoserError,
    Diagnosis,
    Dmp,
    IkSolution,
    ModelFileError,
    Monitor,
    MonitorError,
    PrimitiveError,
    Robot,
    RobotError,
    SegmentationError,
    SegmentationModel,
    SeriesError,
    SpairError,
    __version__,
    segment,
)

__all__ = [
    "Alarm",
    "Chain",
    "Diagnoser",
    "DiagnoserError",
    "Diagnosis",
    "Dmp",
    "IkSolution",
    "ModelFileError",
    "Monitor",
    "MonitorError",
    "PrimitiveError",
    "Robot",
    "RobotError",
    "SegmentationError",
    "SegmentationModel",
    "SeriesError",
    "SpairError",
    "__version__",
    "segment",
]
