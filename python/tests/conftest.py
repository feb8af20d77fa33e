"""Shared fixtures: the repository's demo data, the `spair` command line."""

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
KITTING = REPO / "demos" / "kitting"
SYNTH = REPO / "demos" / "synthetic"
BAXTER = REPO / "robots" / "baxter.urdf"
# The six IMP features of the kitting runs (examples/monitor_csv_stream.rs).
FEATURES = ["f_norm", "m_norm", "v_lin", "v_ang", "tactile_l_std", "tactile_r_std"]


def read_csv(path, columns, text=()):
    """(time, samples x columns, {text column: labels}) of a CSV file."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    time = np.array([float(r["time"]) for r in rows])
    data = np.array([[float(r[c]) for c in columns] for r in rows])
    return time, data, {c: [r[c] for r in rows] for c in text}


@pytest.fixture(scope="session")
def kitting():
    """The three shipped kitting runs: list of (time, features, skills)."""
    out = []
    for i in range(3):
        t, x, s = read_csv(KITTING / f"run_00{i}.csv", FEATURES, ["skill"])
        out.append((t, x, s["skill"]))
    return out


@pytest.fixture(scope="session")
def spair_bin():
    """The `spair` binary `cargo test` builds (SPAIR_BIN overrides)."""
    path = Path(os.environ.get("SPAIR_BIN", REPO / "target" / "debug" / "spair"))
    if not path.exists():
        pytest.skip(f"{path} not built (cargo test builds it)")
    return path


def run_cli(spair_bin, *args, ok=(0,)):
    """Run the command line; returns the completed process (stdout as text)."""
    p = subprocess.run(
        [str(spair_bin), *map(str, args)], capture_output=True, text=True, cwd=REPO
    )
    assert p.returncode in ok, f"spair {' '.join(map(str, args))}: {p.stderr}"
    return p
