"""Segmentation with the sticky HDP-VAR-HMM, as `spair segment`."""

import csv

import numpy as np
import pytest

import spair
from conftest import SYNTH, read_csv, run_cli

COLUMNS = ["y0", "y1", "y2"]
FAST = dict(iterations=30, burn_in=10, seed=0)


@pytest.fixture(scope="module")
def synth():
    out = []
    for i in range(2):
        t, x, m = read_csv(SYNTH / f"synth-0{i}.csv", COLUMNS, ["mode"])
        out.append((t, x, np.array([int(v) for v in m["mode"]])))
    return out


def test_labels_match_the_cli(spair_bin, synth, tmp_path):
    labels, model = spair.segment(
        [x for _, x, _ in synth], times=[t for t, _, _ in synth], columns=COLUMNS, **FAST
    )
    out = tmp_path / "seg"
    run_cli(spair_bin, "segment", SYNTH / "synth-00.csv", SYNTH / "synth-01.csv",
            "--columns", ",".join(COLUMNS), "--iterations", 30, "--burn-in", 10,
            "--seed", 0, "--quiet", "--out", out)
    for i, lab in enumerate(labels):
        with open(out / f"synth-0{i}.labels.csv", newline="") as f:
            cli = [int(r["state"]) for r in csv.DictReader(f)]
        assert lab.dtype == np.int64 and lab.tolist() == cli
    cli_model = spair.SegmentationModel.load(out / "model.json")
    assert cli_model.columns == model.columns == COLUMNS
    assert np.allclose(cli_model.transition_matrix, model.transition_matrix)


def test_segments_follow_the_true_modes(synth):
    labels, model = spair.segment([x for _, x, _ in synth], **FAST)
    assert [len(lab) for lab in labels] == [len(x) for _, x, _ in synth]
    truth = np.concatenate([m for _, _, m in synth])
    found = np.concatenate(labels)
    # Many-to-one accuracy: each found state votes for its most frequent true mode.
    hits = sum(np.bincount(truth[found == k]).max() for k in np.unique(found))
    assert hits / len(truth) > 0.9
    pi = model.transition_matrix
    assert pi.shape == (model.num_states, model.num_states)
    assert np.allclose(pi.sum(axis=1), 1.0)


def test_same_seed_same_labels_and_file_round_trip(synth, tmp_path):
    data = [x for _, x, _ in synth]
    a, m = spair.segment(data, **FAST)
    b, _ = spair.segment(data, **FAST)
    assert all((x == y).all() for x, y in zip(a, b))
    m.save(tmp_path / "model.json")
    back = spair.SegmentationModel.load(tmp_path / "model.json")
    assert back.log_likelihood(data[0]) == pytest.approx(m.log_likelihood(data[0]))
    assert m.log_likelihood(data[0]) > m.log_likelihood(data[0][::-1].copy() * 3.0)


def test_errors_carry_the_library_messages(synth):
    x = synth[0][1]
    with pytest.raises(spair.SegmentationError, match=r"^invalid parameter `truncation`: must be ≥ 1$"):
        spair.segment([x], truncation=0)
    with pytest.raises(spair.SeriesError, match=r"non-finite value in sample 3 column `x1`"):
        bad = x.copy()
        bad[3, 1] = np.inf
        spair.segment([bad], **FAST)
    with pytest.raises(spair.SegmentationError, match=r"no input"):
        spair.segment([])
    with pytest.raises(ValueError, match=r"times: 1 entries for 2 arrays"):
        spair.segment([x, x], times=[synth[0][0]])
