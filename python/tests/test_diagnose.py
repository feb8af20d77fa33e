"""The anomaly diagnoser: one HMM per anomaly type."""

import numpy as np
import pytest

import spair

FAST = dict(iterations=30, burn_in=10, seed=0, truncation=3)


def window(rng, kind, n=120):
    """A 2-channel VAR(1) window: `slow` (strong persistence) or `fast` (noise)."""
    a = 0.95 if kind == "slow" else -0.5
    x = np.zeros((n, 2))
    for t in range(1, n):
        x[t] = a * x[t - 1] + rng.normal(0.0, 1.0, 2)
    return x


@pytest.fixture(scope="module")
def trained():
    rng = np.random.default_rng(0)
    kinds = ["slow", "fast"] * 4
    windows = [window(rng, k) for k in kinds]
    return spair.Diagnoser.train(windows, kinds, columns=["a", "b"], **FAST)


def test_held_out_windows_get_their_type(trained):
    rng = np.random.default_rng(1)
    assert trained.classes == ["fast", "slow"]
    for kind in ["slow", "fast", "slow", "fast"]:
        d = trained.diagnose(window(rng, kind))
        assert d.best_class == kind and d.label == kind
        assert d.classes == trained.classes
        assert d.probabilities.sum() == pytest.approx(1.0)
        assert d.confidence == pytest.approx(d.probabilities.max())
        assert d.scores.shape == (2,)


def test_model_file_round_trip(trained, tmp_path):
    trained.save(tmp_path / "diag.json")
    back = spair.Diagnoser.load(tmp_path / "diag.json")
    w = window(np.random.default_rng(2), "slow")
    assert back.diagnose(w).scores.tolist() == trained.diagnose(w).scores.tolist()
    with pytest.raises(spair.ModelFileError, match=r"holds a `spair.diagnoser` model, expected `spair.monitor`"):
        spair.Monitor.load(tmp_path / "diag.json")


def test_errors_carry_the_library_messages(trained):
    with pytest.raises(spair.SeriesError, match=r"expected 120 samples x 2 columns"):
        trained.diagnose(np.zeros((120, 3)))
    with pytest.raises(spair.DiagnoserError, match=r"sampling period 0.5 s differs"):
        trained.diagnose(np.zeros((120, 2)), np.arange(120) * 0.5)
    with pytest.raises(ValueError, match=r"labels: 1 labels for 2 windows"):
        spair.Diagnoser.train([np.zeros((50, 2))] * 2, ["a"])
    with pytest.raises(spair.DiagnoserError, match=r"invalid diagnoser option `downsample`"):
        spair.Diagnoser.train([np.zeros((50, 2))] * 2, ["a", "b"], downsample=0)
