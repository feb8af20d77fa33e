//! Cholesky factorisation `A = L Lᵀ` (faer) with a jitter policy for matrices that
//! are positive semi-definite up to rounding, as gram matrices often are.
//!
//! # Jitter policy
//! 1. Try the exact matrix.
//! 2. On failure, add `ε · mean(diag A)` to the diagonal with
//!    `ε = initial` (default `1e-10`), then `ε ×= factor` (default 10) after each
//!    failure, up to `ε = max` (default `1e-4`) inclusive.
//! 3. If even `max` fails, return [`CholeskyError::NotPositiveDefinite`], naming the
//!    largest jitter tried.
//!
//! The relative jitter `ε` and the absolute amount added to the diagonal are
//! reported ([`Cholesky::jitter`], [`Cholesky::jitter_added`]) so that a model can
//! store them and refactorise identically after loading. This is the policy of
//! GPML's reference code and GPy (`jitchol`), scaled to the matrix.

use faer::linalg::solvers::{DenseSolveCore, Llt};
use faer::linalg::triangular_solve::{
    solve_lower_triangular_in_place, solve_upper_triangular_in_place,
};
use faer::{Mat, MatRef, Side};
use serde::{Deserialize, Serialize};

/// Errors of the Cholesky factorisation.
#[derive(Debug, thiserror::Error)]
pub enum CholeskyError {
    /// The matrix is not square.
    #[error("Cholesky: matrix is {rows}×{cols}, not square")]
    NotSquare {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
    /// The matrix is empty.
    #[error("Cholesky: matrix is empty")]
    Empty,
    /// The matrix holds NaN or infinity.
    #[error("Cholesky: matrix holds a non-finite value at ({row}, {col})")]
    NonFinite {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
    },
    /// Not positive definite even after the largest jitter.
    #[error("Cholesky: {n}×{n} matrix is not positive definite, even with jitter {max_jitter:e} × mean(diag) = {added:e} added to the diagonal (pivot {pivot} failed); the gram matrix is singular or indefinite — check for duplicated inputs, a too-long length-scale or too-small noise")]
    NotPositiveDefinite {
        /// Size of the matrix.
        n: usize,
        /// Largest relative jitter tried.
        max_jitter: f64,
        /// Absolute amount added to the diagonal at that jitter.
        added: f64,
        /// Index of the failing pivot at the last attempt.
        pivot: usize,
    },
    /// The jitter policy is invalid.
    #[error("Cholesky: invalid jitter policy: {0}")]
    BadPolicy(&'static str),
}

/// How much jitter may be added to the diagonal (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JitterPolicy {
    /// First relative jitter tried after the exact matrix fails.
    pub initial: f64,
    /// Multiplier between attempts (> 1).
    pub factor: f64,
    /// Largest relative jitter tried.
    pub max: f64,
}

impl Default for JitterPolicy {
    /// `1e-10`, ×10, up to `1e-4`.
    fn default() -> Self {
        Self {
            initial: 1e-10,
            factor: 10.0,
            max: 1e-4,
        }
    }
}

impl JitterPolicy {
    /// No jitter at all: the exact matrix or an error.
    pub fn none() -> Self {
        Self {
            initial: 0.0,
            factor: 10.0,
            max: 0.0,
        }
    }

    /// Validate the policy (finite, `0 ≤ initial ≤ max`, `factor > 1`).
    pub fn check(&self) -> Result<(), CholeskyError> {
        if !(self.initial >= 0.0 && self.initial.is_finite()) {
            return Err(CholeskyError::BadPolicy("initial must be finite and >= 0"));
        }
        if !(self.max >= self.initial && self.max.is_finite()) {
            return Err(CholeskyError::BadPolicy(
                "max must be finite and >= initial",
            ));
        }
        if !(self.factor > 1.0 && self.factor.is_finite()) {
            return Err(CholeskyError::BadPolicy("factor must be finite and > 1"));
        }
        Ok(())
    }
}

/// A Cholesky factor `A + δI = L Lᵀ`, with the jitter `δ` that was needed.
#[derive(Debug, Clone)]
pub struct Cholesky {
    llt: Llt<f64>,
    jitter: f64,
    added: f64,
}

impl Cholesky {
    /// Factorise the symmetric matrix `a` (its lower triangle is read) following the
    /// jitter policy.
    pub fn new(a: MatRef<'_, f64>, policy: &JitterPolicy) -> Result<Self, CholeskyError> {
        policy.check()?;
        let n = a.nrows();
        if n != a.ncols() {
            return Err(CholeskyError::NotSquare {
                rows: n,
                cols: a.ncols(),
            });
        }
        if n == 0 {
            return Err(CholeskyError::Empty);
        }
        for j in 0..n {
            for i in j..n {
                if !a[(i, j)].is_finite() {
                    return Err(CholeskyError::NonFinite { row: i, col: j });
                }
            }
        }
        let mean_diag = (0..n).map(|i| a[(i, i)]).sum::<f64>() / n as f64;
        // A non-positive mean diagonal cannot be rescued by a relative jitter; use 1
        // as the scale so that the error still reports what was tried.
        let scale = if mean_diag > 0.0 { mean_diag } else { 1.0 };
        let mut eps = 0.0;
        let mut pivot;
        loop {
            let added = eps * scale;
            let result = if added == 0.0 {
                a.llt(Side::Lower)
            } else {
                let mut b = a.to_owned();
                for i in 0..n {
                    b[(i, i)] += added;
                }
                b.llt(Side::Lower)
            };
            match result {
                Ok(llt) => {
                    return Ok(Self {
                        llt,
                        jitter: eps,
                        added,
                    })
                }
                Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                    pivot = index;
                }
            }
            if eps >= policy.max {
                return Err(CholeskyError::NotPositiveDefinite {
                    n,
                    max_jitter: eps,
                    added,
                    pivot,
                });
            }
            eps = if eps == 0.0 {
                policy.initial.max(f64::MIN_POSITIVE)
            } else {
                (eps * policy.factor).min(policy.max)
            };
        }
    }

    /// Factorise with exactly the absolute diagonal addition `added` (used to
    /// reproduce a stored factorisation); no further jitter is tried.
    pub fn with_added(a: MatRef<'_, f64>, added: f64, jitter: f64) -> Result<Self, CholeskyError> {
        let n = a.nrows();
        if n != a.ncols() {
            return Err(CholeskyError::NotSquare {
                rows: n,
                cols: a.ncols(),
            });
        }
        let mut b = a.to_owned();
        for i in 0..n {
            b[(i, i)] += added;
        }
        match b.llt(Side::Lower) {
            Ok(llt) => Ok(Self { llt, jitter, added }),
            Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                Err(CholeskyError::NotPositiveDefinite {
                    n,
                    max_jitter: jitter,
                    added,
                    pivot: index,
                })
            }
        }
    }

    /// Lower-triangular factor `L`.
    pub fn l(&self) -> MatRef<'_, f64> {
        self.llt.L()
    }

    /// Relative jitter `ε` used (0 when the exact matrix factorised).
    pub fn jitter(&self) -> f64 {
        self.jitter
    }

    /// Absolute amount `δ = ε · mean(diag)` added to the diagonal.
    pub fn jitter_added(&self) -> f64 {
        self.added
    }

    /// Size of the matrix.
    pub fn dim(&self) -> usize {
        self.llt.L().nrows()
    }

    /// `log det(A + δI) = 2 Σ log L_ii`.
    pub fn log_det(&self) -> f64 {
        2.0 * (0..self.dim())
            .map(|i| self.llt.L()[(i, i)].ln())
            .sum::<f64>()
    }

    /// `L \ B` (forward substitution), in place.
    pub fn solve_l_in_place(&self, b: &mut Mat<f64>) {
        solve_lower_triangular_in_place(self.llt.L(), b.as_mut(), faer::get_global_parallelism());
    }

    /// `Lᵀ \ B` (back substitution), in place.
    pub fn solve_lt_in_place(&self, b: &mut Mat<f64>) {
        solve_upper_triangular_in_place(
            self.llt.L().transpose(),
            b.as_mut(),
            faer::get_global_parallelism(),
        );
    }

    /// `(A + δI)⁻¹ B = Lᵀ \ (L \ B)` (GPML Alg. 2.1 line 3).
    pub fn solve(&self, b: MatRef<'_, f64>) -> Mat<f64> {
        let mut x = b.to_owned();
        self.solve_l_in_place(&mut x);
        self.solve_lt_in_place(&mut x);
        x
    }

    /// `(A + δI)⁻¹`.
    pub fn inverse(&self) -> Mat<f64> {
        self.llt.inverse()
    }
}
