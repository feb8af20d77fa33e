"""Monitor a CSV stream with spair's anomaly monitor, one sample at a time.

    python monitor_csv_stream.py                        # the shipped demo stream
    python monitor_csv_stream.py live.csv               # your stream, from a file
    my_logger | python monitor_csv_stream.py -          # ... or from standard input
    python monitor_csv_stream.py live.csv --model m.json   # a model from `spair monitor train`

Without --model the monitor is trained here on the shipped nominal kitting runs
(demos/kitting/run_000.csv and run_001.csv, the six IMP features, one model per
skill), as examples/monitor_csv_stream.rs does. The stream is a CSV text with a
header line naming at least the model's columns, the time column and (for a
per-skill model) the skill column, in any order; rows are read and observed as
they arrive, and every alarm is printed when it is raised.

Without a stream argument the stream is demos/kitting/run_002.csv (a run
without injected anomalies, not used for training) with a simulated push added
to the force norm f_norm (+8 N from t = 20 s to 21 s), so that there is
something to detect.
"""

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

import spair

REPO = Path(__file__).resolve().parents[2]
TRAINING_RUNS = [REPO / "demos/kitting/run_000.csv", REPO / "demos/kitting/run_001.csv"]
DEMO_STREAM = REPO / "demos/kitting/run_002.csv"
COLUMNS = ["f_norm", "m_norm", "v_lin", "v_ang", "tactile_l_std", "tactile_r_std"]
TIME_COLUMN = "time"
SKILL_COLUMN = "skill"
# Two training runs give 12 executions per skill: a wide band and a short
# debounce, as the Rust example.
C = 5.0
PERSISTENCE = 0.1
# The simulated push of the demo stream: column, start (s), end (s), offset.
PUSH = ("f_norm", 20.0, 21.0, 8.0)


def read_run(path):
    """(time, samples x COLUMNS, skills) of a training CSV file."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    time = np.array([float(r[TIME_COLUMN]) for r in rows])
    data = np.array([[float(r[c]) for c in COLUMNS] for r in rows])
    return time, data, [r[SKILL_COLUMN] for r in rows]


def train():
    runs = [read_run(p) for p in TRAINING_RUNS]
    return spair.Monitor.train(
        [x for _, x, _ in runs],
        [s for _, _, s in runs],
        times=[t for t, _, _ in runs],
        columns=COLUMNS,
        skill_column=SKILL_COLUMN,
        c=C,
        persistence=PERSISTENCE,
    )


def monitor_stream(monitor, lines, push=None):
    """Observe every row of a CSV text stream; returns (rows, alarms)."""
    reader = csv.reader(lines)
    header = next(reader)
    index = {name: i for i, name in enumerate(header)}
    skill_column = monitor.skill_column
    needed = monitor.columns + [TIME_COLUMN] + ([skill_column] if skill_column else [])
    missing = [c for c in needed if c not in index]
    if missing:
        raise SystemExit(f"the stream has no column {missing} (header: {header})")
    cols = [index[c] for c in monitor.columns]
    sample = np.zeros(len(cols))
    rows = alarms = 0
    for row in reader:
        time = float(row[index[TIME_COLUMN]])
        skill = row[index[skill_column]] if skill_column else ""
        for k, i in enumerate(cols):
            sample[k] = float(row[i])
        if push is not None and push[1] <= time < push[2]:
            sample[monitor.columns.index(push[0])] += push[3]
        alarm = monitor.observe(sample, time, skill)
        rows += 1
        if alarm is not None:
            alarms += 1
            print(
                f"ALARM t={alarm.time:.2f} s skill={alarm.skill} "
                f"({alarm.skill_time:.2f} s in) score={alarm.score:.1f} "
                f"threshold={alarm.threshold:.1f}",
                flush=True,
            )
    return rows, alarms


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stream", nargs="?", help="CSV file, or - for standard input")
    ap.add_argument("--model", help="a monitor model file (spair monitor train)")
    args = ap.parse_args()
    monitor = spair.Monitor.load(args.model) if args.model else train()
    print(f"monitoring {monitor.columns} of skills {monitor.skills}", flush=True)
    if args.stream == "-":
        rows, alarms = monitor_stream(monitor, sys.stdin)
    else:
        path = Path(args.stream) if args.stream else DEMO_STREAM
        with open(path, newline="") as f:
            rows, alarms = monitor_stream(monitor, f, None if args.stream else PUSH)
    print(f"{rows} samples, {alarms} alarm(s)")


if __name__ == "__main__":
    main()
