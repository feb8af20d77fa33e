"""Type stubs of the spair package (the compiled module ``spair._spair``)."""

from os import PathLike
from typing import Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
FloatArray = npt.NDArray[np.float64]
StrPath = Union[str, PathLike[str]]

class SpairError(Exception):
    """Base class of every error spair raises."""

class SeriesError(SpairError):
    """Arrays that do not form a time series (shape, non-finite values, time order)."""

class ModelFileError(SpairError):
    """A model file that cannot be read or written (I/O, corrupt, wrong kind or version)."""

class SegmentationError(SpairError):
    """Errors of the sticky HDP-VAR-HMM (parameters, data, numerics)."""

class MonitorError(SpairError):
    """Errors of the log-likelihood monitor (parameters, data, training)."""

class DiagnoserError(SpairError):
    """Errors of the anomaly diagnoser."""

class PrimitiveError(SpairError):
    """Errors of DMP fitting and rollout."""

class RobotError(SpairError):
    """Errors of URDF loading, chains and kinematics."""

class Alarm:
    """An anomaly the monitor raised."""

    time: float
    """Time of the sample that raised it (s)."""
    skill: str
    """Skill running at that time."""
    skill_time: float
    """Time since the skill started (s)."""
    score: float
    """The tested score (cumulative log-likelihood, or the latent-state score)."""
    threshold: float
    """The threshold it fell below."""
    margin: float
    """``score - threshold`` (negative)."""
    columns: list[str]
    """The monitor's columns (of ``window``)."""
    index: int | None
    """Row of the ``observe_many`` batch (``None`` from ``observe``)."""
    @property
    def window(self) -> FloatArray:
        """The most recent raw samples (oldest first), ``samples x columns``."""

class Monitor:
    """The IMP log-likelihood monitor: one sticky HDP-VAR-HMM and threshold
    curve per skill; ``observe`` feeds one sample and returns an ``Alarm`` when
    the skill's cumulative log-likelihood falls below its threshold."""

    @staticmethod
    def train(
        runs: Sequence[ArrayLike],
        skills: Sequence[str | Sequence[str] | None] | None = None,
        *,
        times: Sequence[ArrayLike] | None = None,
        columns: Sequence[str] | None = None,
        skill_column: str | None = "skill",
        c: float | None = None,
        folds: int | None = None,
        downsample: int | None = None,
        truncation: int | None = None,
        ar_order: int | None = None,
        iterations: int | None = None,
        burn_in: int | None = None,
        seed: int | None = None,
        threshold: str | None = None,
        band: str | None = None,
        persistence: float | None = None,
        latent_window: int | None = None,
    ) -> Monitor:
        """Train on nominal runs (``samples x columns`` arrays).

        ``skills[i]`` labels run ``i``: one string for the whole run, one
        string per row, or ``None`` (one unnamed skill). ``times[i]`` are its
        time stamps in s (default 0, 1, 2, ...); ``columns`` names the columns
        (default ``x0, x1, ...``; a model for ``spair monitor run`` needs the
        CSV's names). ``skill_column`` is recorded in the model as the CSV
        column naming each row's skill (dropped for a model without skills);
        the model also records the time column ``time`` and the runs' median
        sampling period, which ``spair monitor run`` checks its input against.
        Unset options take ``spair monitor train``'s defaults (c = 3, 3 folds,
        L = 5, r = 1, 100 iterations, burn-in a third of them, seed 0,
        cumulative threshold, Student band, no persistence).
        """
    @staticmethod
    def load(path: StrPath) -> Monitor:
        """Read a model file written by ``save`` or ``spair monitor train``."""
    def save(self, path: StrPath) -> None:
        """Write the model file (atomically), readable by ``spair monitor run|eval``."""
    def with_detection(
        self,
        *,
        threshold: str | None = None,
        band: str | None = None,
        c: float | None = None,
        persistence: float | None = None,
    ) -> Monitor:
        """A new monitor on the same model deciding by another rule (unset: as now)."""
    def observe(
        self, sample: ArrayLike, time: float | None = None, skill: str = ""
    ) -> Alarm | None:
        """Feed one sample (one value per column); ``time`` in s defaults to
        the number of samples observed so far times the model's sampling period
        (refused when the rule has a persistence); given times must be at the
        model's rate (the median of the first 20 intervals within 5 %, else
        ``MonitorError``); ``skill`` names the running skill. Returns an ``Alarm`` on
        the first threshold crossing of a skill execution, else ``None``."""
    def observe_many(
        self,
        samples: ArrayLike,
        times: ArrayLike | None = None,
        skills: str | Sequence[str] | None = None,
    ) -> list[Alarm]:
        """Feed a batch (``samples x columns``, rows in order); returns the
        alarms raised, each with its row in ``index``."""
    def reset(self) -> None:
        """Forget the current execution; the default time restarts at 0."""
    def status(self) -> dict[str, object] | None:
        """``skill``, ``step``, ``score`` and ``threshold`` after the latest
        modelled sample, or ``None`` before any."""
    @property
    def columns(self) -> list[str]:
        """Signal columns, in the order ``observe`` expects."""
    @property
    def skills(self) -> list[str]:
        """The monitored skills."""
    @property
    def unmonitored(self) -> list[tuple[str, str]]:
        """Skills seen in training but not monitored, with the reason."""
    @property
    def skill_column(self) -> str | None:
        """The column naming each row's skill (``None``: one skill per recording)."""
    @property
    def detection(self) -> dict[str, object]:
        """The detection rule: ``threshold``, ``band``, ``c``, ``persistence``."""

class SegmentationModel:
    """A fitted segmentation model: the file ``spair segment`` writes."""

    @staticmethod
    def load(path: StrPath) -> SegmentationModel:
        """Read a model file written by ``save`` or ``spair segment``."""
    def save(self, path: StrPath) -> None:
        """Write the model file (atomically)."""
    @property
    def columns(self) -> list[str]:
        """Signal columns, in order."""
    @property
    def downsample(self) -> int:
        """Block-average factor applied before fitting."""
    @property
    def num_states(self) -> int:
        """Number of states L (the weak-limit truncation)."""
    @property
    def ar_order(self) -> int:
        """VAR order r."""
    @property
    def transition_matrix(self) -> FloatArray:
        """Transition probabilities (L x L, rows sum to 1)."""
    def log_likelihood(self, data: ArrayLike, time: ArrayLike | None = None) -> float:
        """``log p(y_{r+1:T} | y_{1:r})`` of a recording, prepared as in training."""

def segment(
    recordings: Sequence[ArrayLike],
    *,
    times: Sequence[ArrayLike] | None = None,
    columns: Sequence[str] | None = None,
    standardize: bool = False,
    downsample: int = 1,
    min_duration: float = 0.0,
    truncation: int | None = None,
    ar_order: int | None = None,
    iterations: int | None = None,
    burn_in: int | None = None,
    chains: int | None = None,
    seed: int | None = None,
    kappa: float | None = None,
    affine: bool | None = None,
) -> tuple[list[npt.NDArray[np.int64]], SegmentationModel]:
    """Segment recordings (``samples x columns``) with the sticky HDP-VAR-HMM.

    Returns one array of state labels per recording (one per row, numbered
    in order of first appearance) and the fitted model. ``min_duration`` (s)
    sets the minimum dwell; unset sampler options take ``spair segment``'s
    defaults (L = 10, r = 1, 200 iterations, 50 burn-in, 2 chains, seed 0).
    """

class Diagnosis:
    """The diagnosis of one window."""

    label: str | None
    """The anomaly type, or ``None`` for unknown (the best class rejected it)."""
    best_class: str
    """The best-scoring class (also when the label is unknown)."""
    confidence: float
    """Calibrated probability of ``best_class`` among the known types."""
    samples: int
    """Modelled samples of the window."""
    classes: list[str]
    """Class names, in model order."""
    @property
    def probabilities(self) -> FloatArray:
        """Calibrated probabilities of every class, in ``classes`` order."""
    @property
    def scores(self) -> FloatArray:
        """Per-sample log-likelihood of the window under each class model."""

class Diagnoser:
    """A trained anomaly diagnoser: the file ``spair diagnose train`` writes."""

    @staticmethod
    def train(
        windows: Sequence[ArrayLike],
        labels: Sequence[str],
        *,
        times: Sequence[ArrayLike] | None = None,
        columns: Sequence[str] | None = None,
        standardize: bool | None = None,
        downsample: int | None = None,
        tare: float | None = None,
        truncation: int | None = None,
        ar_order: int | None = None,
        iterations: int | None = None,
        burn_in: int | None = None,
        seed: int | None = None,
    ) -> Diagnoser:
        """Train on labelled windows: one sticky HDP-VAR-HMM per label,
        calibrated confidence and unknown thresholds."""
    @staticmethod
    def load(path: StrPath) -> Diagnoser:
        """Read a model file written by ``save`` or ``spair diagnose train``."""
    def save(self, path: StrPath) -> None:
        """Write the model file (atomically)."""
    def diagnose(self, window: ArrayLike, time: ArrayLike | None = None) -> Diagnosis:
        """Diagnose one window (the diagnoser's columns, in order)."""
    @property
    def classes(self) -> list[str]:
        """Anomaly types, in model order."""
    @property
    def columns(self) -> list[str]:
        """Signal columns, in order."""

class Dmp:
    """A fitted joint-space DMP (Ijspeert et al. 2013)."""

    @staticmethod
    def fit(
        demos: Sequence[ArrayLike],
        *,
        times: Sequence[ArrayLike] | None = None,
        period: float | None = None,
        n_basis: int | None = None,
        alpha_z: float | None = None,
        beta_z: float | None = None,
        alpha_x: float | None = None,
        fit: str | None = None,
        ridge_lambda: float | None = None,
    ) -> Dmp:
        """Fit one DMP to demonstrations (``samples x dof``) with their
        ``times`` or one sampling ``period``; ``fit`` is ``"ridge"`` or ``"lwr"``."""
    def rollout(
        self,
        dt: float,
        *,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float | None = None,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(time, position, velocity)`` from ``start`` to ``goal`` over ``tau`` s."""
    def to_json(self) -> str:
        """The DMP as JSON."""
    @staticmethod
    def from_json(text: str) -> Dmp:
        """A DMP from ``to_json``'s text."""
    @property
    def dim(self) -> int:
        """Degrees of freedom."""
    @property
    def start(self) -> FloatArray:
        """Default start (mean over the demonstrations)."""
    @property
    def goal(self) -> FloatArray:
        """Default goal (mean over the demonstrations)."""
    @property
    def tau(self) -> float:
        """Default duration (s)."""
    @property
    def weights(self) -> FloatArray:
        """Forcing-term weights, dof x basis functions."""

class IkSolution:
    """The result of an IK solve."""

    position_error: float
    """Distance from the target position (m)."""
    orientation_error: float | None
    """Rotation angle to the target orientation (rad; ``None`` for a position target)."""
    converged: bool
    """Both residuals within the tolerances."""
    attempts: int
    """Attempts made (1 = converged from the seed)."""
    iterations: int
    """Iterations over all attempts."""
    @property
    def joints(self) -> FloatArray:
        """Joint values in chain order, within the limits."""

class Chain:
    """A kinematic chain between two links (one value per moving joint)."""

    @property
    def joint_names(self) -> list[str]:
        """Moving joints, in order."""
    @property
    def dof(self) -> int:
        """Number of moving joints."""
    @property
    def limits(self) -> FloatArray:
        """Position limits (dof x 2: lower, upper)."""
    def fk(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Tip pose in the base frame: ``(position [x, y, z], quaternion [x, y, z, w])``."""
    def fk_matrix(self, q: ArrayLike) -> FloatArray:
        """Tip pose as a 4 x 4 homogeneous transform."""
    def jacobian(self, q: ArrayLike) -> FloatArray:
        """Geometric Jacobian (6 x dof: linear rows, then angular), base frame."""
    def ik(
        self,
        position: ArrayLike,
        orientation: ArrayLike | None = None,
        *,
        seed: ArrayLike | None = None,
        position_tolerance: float | None = None,
        orientation_tolerance: float | None = None,
        max_iterations: int | None = None,
        max_attempts: int | None = None,
        restart_seed: int | None = None,
    ) -> IkSolution:
        """Inverse kinematics for a position (and quaternion ``[x, y, z, w]``)."""

class Robot:
    """A robot model read from a URDF file and checked as a tree."""

    def __init__(self, path: StrPath) -> None: ...
    @property
    def name(self) -> str:
        """The robot's name."""
    @property
    def links(self) -> list[str]:
        """Link names."""
    @property
    def joints(self) -> list[str]:
        """Names of the moving joints."""
    def chain(self, base: str, tip: str) -> Chain:
        """The kinematic chain from link ``base`` to link ``tip``."""
