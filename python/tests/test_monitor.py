"""The monitor: training, observing, model files shared with the command line."""

import json

import numpy as np
import pytest

import spair
from conftest import FEATURES, KITTING, run_cli

# Two runs give 12 executions per skill: c = 5 as examples/monitor_csv_stream.rs.
C = 5.0


@pytest.fixture(scope="module")
def monitor(kitting):
    train = kitting[:2]
    return spair.Monitor.train(
        [x for _, x, _ in train],
        [s for _, _, s in train],
        times=[t for t, _, _ in train],
        columns=FEATURES,
        c=C,
    )


def test_trained_model_describes_its_data(monitor, kitting):
    assert monitor.columns == FEATURES
    assert set(monitor.skills) == set(kitting[0][2])
    assert monitor.skill_column == "skill"
    assert monitor.detection == {
        "threshold": "cumulative",
        "band": "student",
        "c": C,
        "persistence": 0.0,
    }


def test_observe_many_raises_the_alarms_of_observe(monitor, kitting):
    t, x, s = kitting[2]
    one = []
    monitor.reset()
    for i in range(len(t)):
        a = monitor.observe(x[i], t[i], s[i])
        if a is not None:
            assert a.index is None
            one.append((i, a.time, a.skill, a.score))
    monitor.reset()
    batch = [(a.index, a.time, a.skill, a.score) for a in monitor.observe_many(x, t, s)]
    assert one == batch
    assert batch, "the held-out run raises alarms at c = 5 (the Rust example's two)"


def test_an_injected_push_is_detected(monitor, kitting):
    t, x, s = kitting[2]
    x = x.copy()
    push = (t >= 20.0) & (t < 21.0)
    x[push, 0] += 8.0  # +8 N on f_norm, as examples/monitor_csv_stream.rs
    monitor.reset()
    alarms = monitor.observe_many(x, t, s)
    assert any(20.0 <= a.time < 21.5 for a in alarms), alarms
    a = next(a for a in alarms if 20.0 <= a.time < 21.5)
    assert a.margin < 0 and a.score < a.threshold
    assert a.window.shape[1] == len(FEATURES)
    assert np.allclose(a.window[-1], x[a.index])


def test_status_reports_the_latest_step(monitor, kitting):
    t, x, s = kitting[2]
    monitor.reset()
    assert monitor.status() is None
    for i in range(5):
        monitor.observe(x[i], t[i], s[i])
    st = monitor.status()
    assert st["skill"] == s[0] and st["step"] >= 0
    assert np.isfinite(st["score"]) and np.isfinite(st["threshold"])


def test_python_and_cli_train_the_same_model(spair_bin, kitting, tmp_path, monitor):
    cli = tmp_path / "cli.json"
    run_cli(
        spair_bin, "monitor", "train", KITTING / "run_000.csv", KITTING / "run_001.csv",
        "--columns", ",".join(FEATURES), "--skill-column", "skill", "--c", C, "--out", cli,
    )
    py = tmp_path / "py.json"
    monitor.save(py)
    a, b = json.loads(cli.read_text()), json.loads(py.read_text())
    assert a["format"] == b["format"] == "spair.monitor"
    assert a["model"] == b["model"]


def cli_alarms(spair_bin, model, csv):
    p = run_cli(spair_bin, "monitor", "run", "--model", model, csv, ok=(0, 1))
    lines = [json.loads(line) for line in p.stdout.splitlines() if line.startswith("{")]
    return [(round(r["time"], 6), r["skill"]) for r in lines if r.get("type") == "anomaly"]


def test_a_cli_model_loads_in_python_and_alarms_alike(spair_bin, kitting, tmp_path):
    model = tmp_path / "cli.json"
    run_cli(
        spair_bin, "monitor", "train", KITTING / "run_000.csv", KITTING / "run_001.csv",
        "--columns", ",".join(FEATURES), "--skill-column", "skill", "--c", C, "--out", model,
    )
    m = spair.Monitor.load(model)
    t, x, s = kitting[2]
    py = [(round(a.time, 6), a.skill) for a in m.observe_many(x, t, s)]
    assert py == cli_alarms(spair_bin, model, KITTING / "run_002.csv")
    assert py


def test_a_python_model_runs_in_the_cli_alike(spair_bin, monitor, kitting, tmp_path):
    model = tmp_path / "py.json"
    monitor.save(model)
    t, x, s = kitting[2]
    monitor.reset()
    py = [(round(a.time, 6), a.skill) for a in monitor.observe_many(x, t, s)]
    # The model records its skill column: `monitor run` needs no --skill-column.
    assert py == cli_alarms(spair_bin, model, KITTING / "run_002.csv")


def test_a_model_without_skills_records_no_skill_column(kitting):
    t, x, _ = kitting[0]
    runs = [x[i * 300:(i + 1) * 300] for i in range(4)]
    m = spair.Monitor.train(runs, iterations=20, c=C)
    assert m.skills == [""] and m.skill_column is None
    assert m.columns == [f"x{i}" for i in range(len(FEATURES))]
    m.observe(x[1300])  # default time: the sample count
    m.observe(x[1301])  # the first modelled step (VAR order 1)
    assert m.status()["skill"] == ""


def test_with_detection_changes_only_the_rule(monitor, kitting):
    wide = monitor.with_detection(c=50.0, band="gaussian")
    assert wide.detection["c"] == 50.0 and wide.detection["band"] == "gaussian"
    assert monitor.detection["c"] == C
    t, x, s = kitting[2]
    monitor.reset()
    assert len(wide.observe_many(x, t, s)) <= len(monitor.observe_many(x, t, s))


def test_wrong_samples_raise_the_library_errors(monitor):
    with pytest.raises(spair.SeriesError, match=r"data has 2 values, expected 1 samples x 6 columns"):
        monitor.observe([1.0, 2.0], 0.0, "home")
    with pytest.raises(spair.SeriesError, match=r"non-finite value in sample 0 column `v_lin`"):
        monitor.observe([0.0, 0.0, float("nan"), 0.0, 0.0, 0.0], 0.0, "home")
    with pytest.raises(ValueError, match=r"samples: expected a 2-D array"):
        monitor.observe_many(np.zeros(6))
    with pytest.raises(ValueError, match=r"times: 2 values for 3 samples"):
        monitor.observe_many(np.zeros((3, 6)), times=[0.0, 1.0])


def test_times_at_another_rate_are_refused(monitor, kitting):
    t, x, s = kitting[2]
    monitor.reset()
    with pytest.raises(spair.MonitorError, match=r"sampling period .* differs from the training data's"):
        monitor.observe_many(x[:40], 2.0 * t[:40], s[:40])
    monitor.reset()
    monitor.observe_many(x[:40], t[:40], s[:40])


def test_a_persistence_rule_needs_time(monitor):
    m = monitor.with_detection(persistence=0.1)
    with pytest.raises(spair.MonitorError, match=r"give each sample's time"):
        m.observe(np.zeros(6), skill="home")


def test_bad_parameters_raise_the_library_errors(kitting):
    t, x, s = kitting[0]
    with pytest.raises(spair.MonitorError, match=r"^invalid parameters: c must be finite and ≥ 0$"):
        spair.Monitor.train([x], [s], c=-1.0)
    with pytest.raises(spair.MonitorError, match=r"threshold `often`: expected `cumulative` or `latent`"):
        spair.Monitor.train([x], [s], threshold="often")
    with pytest.raises(spair.SegmentationError, match=r"invalid parameter `truncation`"):
        spair.Monitor.train([x], [s], truncation=0)
    with pytest.raises(spair.SeriesError, match=r"time stamps not strictly increasing"):
        spair.Monitor.train([x], [s], times=[np.zeros(len(t))])
    with pytest.raises(ValueError, match=r"runs\[0\]: 3 skill labels for \d+ samples"):
        spair.Monitor.train([x], [["a", "b", "c"]])


def test_model_file_errors(tmp_path, spair_bin):
    with pytest.raises(spair.ModelFileError, match=r"nope.json"):
        spair.Monitor.load(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(spair.ModelFileError, match=r"corrupted or not a spair model file"):
        spair.Monitor.load(bad)
    seg = tmp_path / "seg"
    run_cli(spair_bin, "segment", "demos/synthetic/synth-00.csv", "--columns", "y0,y1",
            "--iterations", 5, "--burn-in", 1, "--quiet", "--out", seg)
    with pytest.raises(spair.ModelFileError, match=r"holds a `spair.segmentation` model, expected `spair.monitor`"):
        spair.Monitor.load(seg / "model.json")
    assert issubclass(spair.ModelFileError, spair.SpairError)
