//! Random variates the sampler needs, drawn so that tiny parameters never underflow.
//!
//! Dirichlet draws with parameters like γ/L ≈ 0.01 produce Gamma variates below
//! `f64::MIN_POSITIVE`; their logarithm would then be −∞ and poison the messages.
//! We therefore draw `log G` directly: for shape `a < 1`,
//! `G = G' · U^{1/a}` with `G' ~ Gamma(a + 1, 1)` and `U ~ Uniform(0, 1)`
//! (Marsaglia & Tsang 2000, §6), so `log G = log G' + log(U) / a`, and normalise
//! with log-sum-exp.

use super::NumericsError;
use rand::Rng;
use rand::RngExt;
use rand_distr::{Distribution, Gamma, StandardNormal};

/// `log G` for `G ~ Gamma(shape, 1)`, exact in log space for small shapes.
///
/// Returns an error if `shape` is not finite and positive.
pub fn log_gamma_variate<R: Rng + ?Sized>(rng: &mut R, shape: f64) -> Result<f64, NumericsError> {
    if !(shape.is_finite() && shape > 0.0) {
        return Err(NumericsError::GammaShape(shape));
    }
    if shape >= 1.0 {
        let g = Gamma::new(shape, 1.0).map_err(|e| distribution("", e))?;
        let x: f64 = g.sample(rng);
        Ok(x.ln())
    } else {
        let g = Gamma::new(shape + 1.0, 1.0).map_err(|e| distribution("", e))?;
        let x: f64 = g.sample(rng);
        // U in (0, 1]: avoid log(0).
        let u: f64 = 1.0 - rng.random::<f64>();
        Ok(x.ln() + u.ln() / shape)
    }
}

/// `G ~ Gamma(shape, rate)` (shape/**rate** parametrisation, as in the papers).
pub fn gamma_shape_rate<R: Rng + ?Sized>(
    rng: &mut R,
    shape: f64,
    rate: f64,
) -> Result<f64, NumericsError> {
    if !(rate.is_finite() && rate > 0.0) {
        return Err(NumericsError::GammaRate(rate));
    }
    Ok((log_gamma_variate(rng, shape)? - rate.ln()).exp())
}

/// `log p` for `p ~ Dirichlet(alpha)`, written into `out` (log-space, sums to 1
/// after exponentiation). Entries with `alpha_k = 0` are exactly impossible: their
/// log-probability is −∞.
pub fn log_dirichlet<R: Rng + ?Sized>(
    rng: &mut R,
    alpha: &[f64],
    out: &mut [f64],
) -> Result<(), NumericsError> {
    for (o, &a) in out.iter_mut().zip(alpha) {
        *o = if a == 0.0 {
            f64::NEG_INFINITY
        } else {
            log_gamma_variate(rng, a)?
        };
    }
    let lse = log_sum_exp(out);
    if !lse.is_finite() {
        return Err(NumericsError::DirichletZero);
    }
    for o in out.iter_mut() {
        *o -= lse;
    }
    Ok(())
}

/// `X ~ Beta(a, b)` through two Gamma variates in log space (robust for tiny `a`, `b`).
pub fn beta<R: Rng + ?Sized>(rng: &mut R, a: f64, b: f64) -> Result<f64, NumericsError> {
    let la = log_gamma_variate(rng, a)?;
    let lb = log_gamma_variate(rng, b)?;
    let m = la.max(lb);
    Ok((la - m).exp() / ((la - m).exp() + (lb - m).exp()))
}

/// A standard normal variate.
pub fn std_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// `log Σ exp(v_i)`, −∞ for an empty slice or all −∞.
pub fn log_sum_exp(v: &[f64]) -> f64 {
    let m = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if m == f64::INFINITY {
        return f64::INFINITY;
    }
    m + v.iter().map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Draw an index with probability proportional to `exp(logw_i)`.
pub fn sample_log_weights<R: Rng + ?Sized>(rng: &mut R, logw: &[f64]) -> Option<usize> {
    let m = logw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return None;
    }
    let total: f64 = logw.iter().map(|x| (x - m).exp()).sum();
    let mut u = rng.random::<f64>() * total;
    let mut last = None;
    for (i, x) in logw.iter().enumerate() {
        let w = (x - m).exp();
        if w > 0.0 {
            last = Some(i);
            if u < w {
                return Some(i);
            }
            u -= w;
        }
    }
    last
}

/// [`sample_log_weights`] with a caller-owned buffer for the weights
/// `exp(logw_i − max)`, each computed once; the same draw.
pub fn sample_log_weights_with<R: Rng + ?Sized>(
    rng: &mut R,
    logw: &[f64],
    buf: &mut Vec<f64>,
) -> Option<usize> {
    let m = logw.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return None;
    }
    buf.clear();
    buf.extend(logw.iter().map(|x| (x - m).exp()));
    let total: f64 = buf.iter().sum();
    let mut u = rng.random::<f64>() * total;
    let mut last = None;
    for (i, &w) in buf.iter().enumerate() {
        if w > 0.0 {
            last = Some(i);
            if u < w {
                return Some(i);
            }
            u -= w;
        }
    }
    last
}

/// A distribution's refusal of its parameters, named by `context`.
pub(crate) fn distribution(context: &'static str, e: impl std::fmt::Display) -> NumericsError {
    NumericsError::Distribution {
        context,
        reason: e.to_string(),
    }
}
