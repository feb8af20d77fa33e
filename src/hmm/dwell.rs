//! Minimum-dwell state sequences: every visit to a state lasts at least `D`
//! samples.
//!
//! The sticky prior alone cannot stop a VAR-HMM from switching every few samples
//! when the data are long and the emission model is only approximately right:
//! the likelihood gain of a better local fit outweighs any fixed transition
//! penalty. A minimum dwell is the standard remedy of the HDP-HSMM line of work
//! (Johnson & Willsky 2013, JMLR 14, §4: durations embedded in an expanded HMM).
//! Here each state `k` is expanded into a chain `(k,1) → (k,2) → … → (k,D)`
//! whose first `D − 1` steps are forced; only from `(k,D)` does the sticky
//! transition row `π_k` apply (stay with π_kk, leave to `(j,1)` with π_kj). Each
//! visit thus lasts `D − 1 + Geometric(1 − π_kk)` samples, a shifted geometric
//! duration, and with `D = 1` the model is exactly the ordinary HMM.
//!
//! Transition counts for the HDP updates are taken where π acts: `n_kk` counts
//! stays in `(k,D)`, `n_kj` counts switches; the forced steps carry no
//! information about π and are not counted.
//!
//! Backward messages on the expanded space, in log space:
//! `m_t(k,c) = ℓ_t(k) + m_{t+1}(k,c+1)` for `c < D`, and
//! `m_t(k,D) = logsumexp(log π_kk + ℓ_t(k) + m_{t+1}(k,D),
//!                       logsumexp_{j≠k} [log π_kj + ℓ_t(j) + m_{t+1}(j,1)])`:
//! O(n·(L² + L·D)) time, O(n·L·D) memory.

use super::messages::Transitions;
use super::random::{log_sum_exp, sample_log_weights};
use super::NumericsError;
use rand::Rng;

/// Backward messages on the expanded space: `msg[(t·L + k)·D + (c−1)]` for
/// `t ∈ 1..=n`; returns `log p(y)`.
pub fn backward_dwell(
    tr: &Transitions,
    ll: &[f64],
    n: usize,
    dwell: usize,
    msg: &mut Vec<f64>,
) -> f64 {
    let (l, dd) = (tr.l, dwell.max(1));
    let stride = l * dd;
    msg.clear();
    msg.resize((n + 1) * stride, 0.0);
    let mut enter = vec![0.0; l]; // ℓ_t(j) + m_{t+1}(j,1)
    let mut e = vec![0.0; l];
    let mut terms = vec![0.0; l];
    for t in (1..n).rev() {
        let (head, tail) = msg.split_at_mut((t + 1) * stride);
        let next = &tail[..stride];
        let cur = &mut head[t * stride..(t + 1) * stride];
        let llt = &ll[t * l..(t + 1) * l];
        let mut mx = f64::NEG_INFINITY;
        for j in 0..l {
            enter[j] = llt[j] + next[j * dd];
            let stay = llt[j] + next[j * dd + dd - 1];
            mx = mx.max(enter[j]).max(stay);
        }
        for j in 0..l {
            e[j] = (enter[j] - mx).exp();
        }
        for k in 0..l {
            for c in 0..dd - 1 {
                cur[k * dd + c] = llt[k] + next[k * dd + c + 1];
            }
            // Shared-maximum log-sum-exp over the row (as in `messages::backward`);
            // an underflowing row is recomputed exactly.
            let stay = llt[k] + next[k * dd + dd - 1];
            let row = &tr.pi[k * l..(k + 1) * l];
            let mut s = row[k] * (stay - mx).exp();
            for j in 0..l {
                if j != k {
                    s += row[j] * e[j];
                }
            }
            cur[k * dd + dd - 1] = if s > 0.0 {
                mx + s.ln()
            } else {
                for j in 0..l {
                    terms[j] = tr.log_pi[k * l + j] + if j == k { stay } else { enter[j] };
                }
                log_sum_exp(&terms)
            };
        }
    }
    let first: Vec<f64> = (0..l)
        .map(|k| tr.log_pi0[k] + ll[k] + if n > 1 { msg[stride + k * dd] } else { 0.0 })
        .collect();
    log_sum_exp(&first)
}

/// Draw a state sequence from `p(z | y, θ)` under the minimum dwell, given the
/// messages of [`backward_dwell`]. Also returns the transition counts where π acts
/// (L×L), accumulated into `counts`.
#[allow(clippy::too_many_arguments)] // mirrors `sample_states` plus dwell and counts
pub fn sample_states_dwell<R: Rng + ?Sized>(
    rng: &mut R,
    tr: &Transitions,
    ll: &[f64],
    msg: &[f64],
    n: usize,
    dwell: usize,
    z: &mut Vec<usize>,
    counts: &mut [u64],
) -> Result<(), NumericsError> {
    let (l, dd) = (tr.l, dwell.max(1));
    let stride = l * dd;
    z.clear();
    if n == 0 {
        return Ok(());
    }
    let next_msg = |t: usize, k: usize, c: usize| -> f64 {
        if t + 1 < n {
            msg[(t + 1) * stride + k * dd + c]
        } else {
            0.0
        }
    };
    let w0: Vec<f64> = (0..l)
        .map(|k| tr.log_pi0[k] + ll[k] + next_msg(0, k, 0))
        .collect();
    let mut k = sample_log_weights(rng, &w0).ok_or(NumericsError::ZeroProbability(0))?;
    let mut c = 0usize; // 0-based counter: c = dd − 1 is the free sub-state
    z.push(k);
    let mut w = vec![0.0; l];
    for t in 1..n {
        if c + 1 < dd {
            c += 1;
        } else {
            for j in 0..l {
                w[j] = tr.log_pi[k * l + j]
                    + ll[t * l + j]
                    + if j == k {
                        next_msg(t, k, dd - 1)
                    } else {
                        next_msg(t, j, 0)
                    };
            }
            let j = sample_log_weights(rng, &w).ok_or(NumericsError::ZeroProbability(t))?;
            counts[k * l + j] += 1;
            if j != k {
                k = j;
                c = 0;
            }
        }
        z.push(k);
    }
    Ok(())
}

/// Most likely state sequence under the minimum dwell (Viterbi on the expanded space).
pub fn viterbi_dwell(tr: &Transitions, ll: &[f64], n: usize, dwell: usize) -> (Vec<usize>, f64) {
    let (l, dd) = (tr.l, dwell.max(1));
    let stride = l * dd;
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let mut delta = vec![f64::NEG_INFINITY; stride];
    for k in 0..l {
        delta[k * dd] = tr.log_pi0[k] + ll[k];
    }
    let mut back = vec![0usize; n * stride];
    let mut next = vec![f64::NEG_INFINITY; stride];
    for t in 1..n {
        for k in 0..l {
            // Forced steps (k, c−1) → (k, c).
            for c in 1..dd {
                next[k * dd + c] = delta[k * dd + c - 1] + ll[t * l + k];
                back[t * stride + k * dd + c] = k * dd + c - 1;
            }
            // Free sub-state: stay, or (if dd == 1) the same as entering.
            let stay_from = if dd > 1 {
                [k * dd + dd - 2, k * dd + dd - 1]
            } else {
                [k * dd, k * dd]
            };
            let stay = delta[stay_from[1]] + tr.log_pi[k * l + k];
            if dd > 1 {
                let forced = delta[stay_from[0]];
                let (v, arg) = if forced >= stay {
                    (forced, stay_from[0])
                } else {
                    (stay, stay_from[1])
                };
                next[k * dd + dd - 1] = v + ll[t * l + k];
                back[t * stride + k * dd + dd - 1] = arg;
            }
            // Entering k from another state's free sub-state.
            let (mut best, mut arg) = if dd == 1 {
                (stay, k * dd)
            } else {
                (f64::NEG_INFINITY, 0)
            };
            for j in 0..l {
                if j == k {
                    continue;
                }
                let v = delta[j * dd + dd - 1] + tr.log_pi[j * l + k];
                if v > best {
                    best = v;
                    arg = j * dd + dd - 1;
                }
            }
            next[k * dd] = best + ll[t * l + k];
            back[t * stride + k * dd] = arg;
        }
        std::mem::swap(&mut delta, &mut next);
    }
    let (mut arg, mut best) = (0, f64::NEG_INFINITY);
    for (s, &v) in delta.iter().enumerate() {
        if v > best {
            best = v;
            arg = s;
        }
    }
    let mut z = vec![0; n];
    let mut s = arg;
    for t in (0..n).rev() {
        z[t] = s / dd;
        if t > 0 {
            s = back[t * stride + s];
        }
    }
    (z, best)
}
