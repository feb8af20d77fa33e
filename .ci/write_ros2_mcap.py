#!/usr/bin/env python3
"""An MCAP file from an independent writer (the `mcap-ros2-support` package), and
the check that `spair bag info` / `spair bag export` read back what it wrote.

    write_ros2_mcap.py write DIR   # DIR/ros2.mcap (zstd chunks) + DIR/expected.json
    write_ros2_mcap.py check DIR   # compares DIR/info.json, DIR/wrench.csv, DIR/joints.csv

/wrench: geometry_msgs/msg/WrenchStamped at 100 Hz for 3 s; /joints:
sensor_msgs/msg/JointState at 50 Hz, three joints whose order in `name` changes
every message (spair's `position.<joint>` must follow the name, not the index).
Values are deterministic (sines of the message index).
"""
import csv
import json
import math
import sys
from pathlib import Path

from mcap_ros2.writer import Writer

T0_SEC = 1_700_000_000
HEADER = """================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
"""
WRENCH = (
    "std_msgs/Header header\nWrench wrench\n" + HEADER
    + "================================================================================\n"
    "MSG: geometry_msgs/Wrench\nVector3 force\nVector3 torque\n"
    "================================================================================\n"
    "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n"
)
JOINTS = (
    "std_msgs/Header header\nstring[] name\nfloat64[] position\n"
    "float64[] velocity\nfloat64[] effort\n" + HEADER
)
NAMES = ["shoulder", "elbow", "wrist"]


def stamp(ns):
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


def wrench_values(k):
    return [math.sin(0.1 * k + j) * (j + 1) for j in range(6)]


def joint_values(k):
    return {n: math.cos(0.05 * k * (j + 1)) for j, n in enumerate(NAMES)}


def write(out: Path):
    out.mkdir(parents=True, exist_ok=True)
    expected = {"wrench": [], "joints": []}
    with open(out / "ros2.mcap", "wb") as f:
        w = Writer(f, chunk_size=4096)
        ws = w.register_msgdef("geometry_msgs/msg/WrenchStamped", WRENCH)
        js = w.register_msgdef("sensor_msgs/msg/JointState", JOINTS)
        for k in range(300):
            ns = T0_SEC * 1_000_000_000 + k * 10_000_000
            v = wrench_values(k)
            msg = {
                "header": {"stamp": stamp(ns), "frame_id": "ft_sensor"},
                "wrench": {
                    "force": {"x": v[0], "y": v[1], "z": v[2]},
                    "torque": {"x": v[3], "y": v[4], "z": v[5]},
                },
            }
            w.write_message("/wrench", ws, msg, log_time=ns, publish_time=ns)
            expected["wrench"].append([k * 0.01] + v)
            if k % 2 == 0:
                q = joint_values(k)
                order = NAMES[k % 3:] + NAMES[:k % 3]
                msg = {
                    "header": {"stamp": stamp(ns), "frame_id": ""},
                    "name": order,
                    "position": [q[n] for n in order],
                    "velocity": [],
                    "effort": [],
                }
                w.write_message("/joints", js, msg, log_time=ns, publish_time=ns)
                expected["joints"].append([k * 0.01] + [q[n] for n in NAMES])
        w.finish()
    (out / "expected.json").write_text(json.dumps(expected))


def compare(name, got_path, want):
    with open(got_path) as f:
        rows = list(csv.reader(f))
    body = [[float(x) for x in r] for r in rows[1:]]
    if len(body) != len(want):
        sys.exit(f"{name}: {len(body)} rows, wrote {len(want)}")
    worst = 0.0
    for i, (g, w) in enumerate(zip(body, want)):
        if len(g) != len(w):
            sys.exit(f"{name}: row {i}: {len(g)} columns, expected {len(w)}")
        # time is a difference of stamps in seconds (1e-9 s resolution); values exact.
        if abs(g[0] - w[0]) > 1e-6:
            sys.exit(f"{name}: row {i}: time {g[0]}, expected {w[0]}")
        for a, b in zip(g[1:], w[1:]):
            worst = max(worst, abs(a - b))
    if worst != 0.0:
        sys.exit(f"{name}: values differ from what was written (max |diff| {worst})")
    print(f"{name}: {len(body)} rows x {len(want[0])} columns equal to what the writer wrote")


def check(out: Path):
    expected = json.loads((out / "expected.json").read_text())
    info = json.loads((out / "info.json").read_text())
    counts = {t["topic"]: (t["count"], t["msg_type"]) for t in info["topics"]}
    want = {
        "/wrench": (300, "geometry_msgs/msg/WrenchStamped"),
        "/joints": (150, "sensor_msgs/msg/JointState"),
    }
    if counts != want or info["problems"]:
        sys.exit(f"bag info: {counts} problems {info['problems']}, expected {want}")
    print(f"bag info: {counts}")
    compare("/wrench", out / "wrench.csv", expected["wrench"])
    compare("/joints", out / "joints.csv", expected["joints"])


if __name__ == "__main__":
    cmd, d = sys.argv[1], Path(sys.argv[2])
    {"write": write, "check": check}[cmd](d)
