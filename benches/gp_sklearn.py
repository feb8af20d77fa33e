"""scikit-learn's GaussianProcessRegressor on the data of `benches/gp.rs`'s
`gp_sparse` group (written with SPAIR_GP_BENCH_DUMP=FILE): one fit with
hyper-parameter optimisation (RBF * constant + white noise, L-BFGS-B, no
restarts, normalize_y) and single-point prediction, timed.

    SPAIR_GP_BENCH_DUMP=/tmp/gp1500.csv cargo bench --bench gp -- gp_sparse
    python3 benches/gp_sklearn.py /tmp/gp1500.csv
"""

import sys
import time

import numpy as np
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel


def fit_and_time(x, y, kernel):
    gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=0)
    t0 = time.perf_counter()
    gp.fit(x, y)
    fit = time.perf_counter() - t0
    reps = 200
    t0 = time.perf_counter()
    for _ in range(reps):
        gp.predict(x[:1], return_std=True)
    pred = (time.perf_counter() - t0) / reps
    print(f"n = {len(x)}, d = {x.shape[1]}: fit {fit:.2f} s, predict_one {pred * 1e6:.0f} µs")
    print(f"  kernel {gp.kernel_}, log marginal likelihood {gp.log_marginal_likelihood_value_:.2f}")


def main(path):
    data = np.loadtxt(path, delimiter=",")
    y, x = data[:, :2], data[:, 2:]
    d = np.sqrt(((x[:200, None, :] - x[None, :200, :]) ** 2).sum(-1))
    l0 = float(np.median(d[np.triu_indices(200, 1)]))
    # scikit-learn's default bounds, then the length-scale kept >= 1 (from the
    # median-distance start the default bounds can run to the 1e-5 corner).
    for bounds in [(1e-5, 1e5), (1.0, 1e5)]:
        kernel = ConstantKernel(1.0) * RBF(l0, length_scale_bounds=bounds) + WhiteKernel(0.01)
        fit_and_time(x, y, kernel)


if __name__ == "__main__":
    main(sys.argv[1])
