"""Time per sample of Monitor.observe and Monitor.observe_many.

    taskset -c 1 python python/bench/observe_overhead.py

The model is the one of benches/monitor.rs (d = 6, L = 5, VAR order 1, one
skill, 4 training runs of 400 samples of a 3-mode switching VAR(1), 10 Gibbs
iterations); the stream is 10,000 samples of another switching VAR(1), seed 99.
Each figure is the best and the median of 7 repeats of the whole stream (the
stream is replayed after a `reset` every repeat). `observe_many` runs the same per-sample
loop inside Rust, so `observe − observe_many` is the cost of crossing into
Python and back per call.
"""

import statistics
import time

import numpy as np

import spair

D, MODES, N = 6, 3, 10_000


def switching_var(seed, n):
    """n samples of a d-dimensional VAR(1) that switches among MODES modes."""
    rng = np.random.default_rng(seed)
    a = [np.diag(rng.uniform(0.5, 0.95, D)) for _ in range(MODES)]
    b = [rng.normal(0.0, 2.0, D) for _ in range(MODES)]
    x = np.zeros((n, D))
    k = 0
    for t in range(1, n):
        if rng.random() < 1 / 80:
            k = rng.integers(MODES)
        x[t] = a[k] @ x[t - 1] + b[k] + rng.normal(0.0, 0.3, D)
    return x


def per_sample(fn, repeats=7):
    runs = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        runs.append((time.perf_counter() - t0) / N * 1e9)
    return min(runs), statistics.median(runs)


def main():
    runs = [switching_var(10 + i, 400) for i in range(4)]
    m = spair.Monitor.train(runs, ["s"] * 4, times=[np.arange(400) * 0.01] * 4,
                            iterations=10, burn_in=2)
    x = switching_var(99, N)
    t = np.arange(N) * 0.01
    rows = list(x)
    times = t.tolist()

    def loop_index():
        m.reset()
        for i in range(N):
            m.observe(x[i], t[i], "s")

    def loop_rows():
        m.reset()
        for row, ti in zip(rows, times):
            m.observe(row, ti, "s")

    def batch():
        m.reset()
        m.observe_many(x, t, "s")

    a = per_sample(loop_index)
    b = per_sample(loop_rows)
    c = per_sample(batch)
    print("ns per sample (best / median of 7)")
    print(f"observe(x[i], t[i], skill), indexing in the loop: {a[0]:5.0f} / {a[1]:5.0f}")
    print(f"observe(row, t, skill), rows prepared:            {b[0]:5.0f} / {b[1]:5.0f}")
    print(f"observe_many(x, t, skill):                        {c[0]:5.0f} / {c[1]:5.0f}")
    print(f"crossing per observe call (rows prepared − batch, best): {b[0] - c[0]:.0f} ns")


if __name__ == "__main__":
    main()
