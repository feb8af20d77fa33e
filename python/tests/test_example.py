"""examples/monitor_csv_stream.py on a CSV stream this test writes."""

import subprocess
import sys
from pathlib import Path

from conftest import KITTING

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "monitor_csv_stream.py"


def test_the_example_flags_a_push_in_a_stream_on_stdin():
    lines = (KITTING / "run_002.csv").read_text().splitlines()
    header = lines[0].split(",")
    t, f = header.index("time"), header.index("f_norm")
    out = [lines[0]]
    for line in lines[1:]:
        row = line.split(",")
        if 20.0 <= float(row[t]) < 21.0:
            row[f] = repr(float(row[f]) + 8.0)
        out.append(",".join(row))
    p = subprocess.run(
        [sys.executable, str(EXAMPLE), "-"],
        input="\n".join(out) + "\n",
        capture_output=True,
        text=True,
        check=True,
    )
    alarms = [line for line in p.stdout.splitlines() if line.startswith("ALARM")]
    assert any(line.startswith("ALARM t=20.") for line in alarms), p.stdout
    assert p.stdout.strip().endswith(f"{len(lines) - 1} samples, {len(alarms)} alarm(s)")
