//! Geweke (2004, JASA 99, "Getting it right") joint-distribution test of the sticky
//! HDP-VAR-HMM Gibbs sampler.
//!
//! - Marginal-conditional simulator: θ from the prior (α+κ, ρ, γ, β, π, A_k, Σ_k),
//!   z from the Markov chain, y from the VAR; the auxiliary tables m, w are drawn
//!   from their conditional given (z, β, α, κ).
//! - Successive-conditional simulator: one Gibbs sweep (`Chain::sweep`) given y,
//!   then fresh y given (z, θ), repeated.
//!
//! Both simulate the joint p(θ, z, y); a sweep that does not leave the posterior
//! invariant makes the two disagree. Each test function g is compared by a z-test
//! of the means, the successive chain's variance of the mean by batch means, at a
//! Bonferroni-corrected level (overall 1 %). A deliberately broken update (the
//! sticky override w omitted, see docs/geweke.md) fails this test.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::hmm::hdp::HdpState;
use spair::hmm::hdp::{BetaPrior, GammaPrior};
use spair::hmm::mniw::MniwPrior;
use spair::hmm::random::{beta, gamma_shape_rate, log_dirichlet, sample_log_weights, std_normal};
use spair::hmm::sampler::{Chain, ChainState};
use spair::hmm::{Design, HdpVarHmmParams, HdpVarHmmValidParams};
use statrs::distribution::{ContinuousCDF, Normal};

/// The small model under test.
struct Setup {
    params: HdpVarHmmValidParams,
    prior: MniwPrior,
    d: usize,
    lengths: Vec<usize>,
}

/// VAR order `order` ∈ {0, 1} (0: a Gaussian emission per state, `y_t = b_k + e_t`).
fn setup(d: usize, dwell: usize, order: usize) -> Setup {
    let p = d * order + 1;
    let params = HdpVarHmmParams::default()
        .truncation(4)
        .ar_order(order)
        .min_dwell(dwell)
        .seed(11)
        .alpha_kappa_prior(GammaPrior {
            shape: 4.0,
            rate: 1.0,
        })
        .gamma_prior(GammaPrior {
            shape: 3.0,
            rate: 1.0,
        })
        .rho_prior(BetaPrior { a: 4.0, b: 2.0 });
    let nu = d as f64 + 4.0;
    let prior = MniwPrior {
        nu,
        s0: nalgebra::DMatrix::identity(d, d) * (0.5 * (nu - d as f64 - 1.0)),
        m: nalgebra::DMatrix::zeros(d, p),
        k: nalgebra::DMatrix::identity(p, p) * 4.0,
    };
    Setup {
        params: params.check().unwrap(),
        prior,
        d,
        lengths: vec![16, 24],
    }
}

/// A draw of (β, α, κ, γ, π, θ) from the prior.
fn prior_draw(rng: &mut StdRng, s: &Setup) -> ChainState {
    let l = s.params.truncation();
    let p = &s.params;
    let ak =
        gamma_shape_rate(rng, p.alpha_kappa_prior().shape, p.alpha_kappa_prior().rate).unwrap();
    let rho = beta(rng, p.rho_prior().a, p.rho_prior().b).unwrap();
    let gamma = gamma_shape_rate(rng, p.gamma_prior().shape, p.gamma_prior().rate).unwrap();
    let mut log_beta = vec![0.0; l];
    log_dirichlet(rng, &vec![gamma / l as f64; l], &mut log_beta).unwrap();
    let hdp = HdpState {
        log_beta,
        alpha: (1.0 - rho) * ak,
        kappa: rho * ak,
        gamma,
    };
    let log_pi = hdp.sample_pi(rng, &vec![0; l * l]).unwrap();
    let post = s.prior.as_posterior().unwrap();
    let (mut a, mut sigma) = (Vec::new(), Vec::new());
    for _ in 0..l {
        let (ak, chol) = post.sample(rng).unwrap();
        let lm = chol.l();
        sigma.push(&lm * lm.transpose());
        a.push(ak);
    }
    ChainState {
        rng: StdRng::seed_from_u64(0),
        hdp,
        z: Vec::new(),
        a,
        sigma,
        log_pi,
    }
}

/// z from the (minimum-dwell) Markov chain: uniform start, π rows after.
fn draw_z(rng: &mut StdRng, st: &ChainState, n: usize, dwell: usize) -> Vec<usize> {
    let l = st.a.len();
    let mut z = vec![rng.random_range(0..l)];
    let mut c = 0;
    for _ in 1..n {
        let k = z[z.len() - 1];
        if c + 1 < dwell {
            c += 1;
            z.push(k);
            continue;
        }
        let j = sample_log_weights(rng, &st.log_pi[k * l..(k + 1) * l]).unwrap();
        if j != k {
            c = 0;
        }
        z.push(j);
    }
    z
}

/// y given (z, θ): `y_t = A_{z_t} [y_{t−1}; 1] + chol(Σ_{z_t}) ε` with y_0 = 0
/// (order 1), or `y_t = b_{z_t} + chol(Σ_{z_t}) ε` (order 0).
fn draw_y(rng: &mut StdRng, st: &ChainState, d: usize, order: usize) -> Vec<Design> {
    st.z.iter()
        .map(|z| {
            let mut data = vec![0.0; d * order];
            for &k in z {
                let prev: Vec<f64> = data[data.len() - d * order..].to_vec();
                let chol = st.sigma[k].clone().cholesky().unwrap().l();
                let e: Vec<f64> = (0..d).map(|_| std_normal(rng)).collect();
                for i in 0..d {
                    let a = &st.a[k];
                    let mut v = a[(i, d * order)];
                    for j in 0..d {
                        v += chol[(i, j)] * e[j];
                        if order == 1 {
                            v += a[(i, j)] * prev[j];
                        }
                    }
                    data.push(v);
                }
            }
            Design::from_rows(&data, d, order, true).unwrap()
        })
        .collect()
}

/// Names of the test functions.
const NAMES: [&str; 13] = [
    "states used",
    "switches",
    "time in state 0",
    "beta_0",
    "max beta",
    "pi_00",
    "alpha",
    "kappa",
    "gamma",
    "A0[0,0]",
    "Sigma0[0,0]",
    "tables m..",
    "overrides w.",
];

fn test_functions(st: &ChainState, m: &[u64], w: &[u64]) -> [f64; 13] {
    let l = st.a.len();
    let mut used = vec![false; l];
    st.z.iter().flatten().for_each(|&k| used[k] = true);
    let switches: usize =
        st.z.iter()
            .map(|z| z.windows(2).filter(|p| p[0] != p[1]).count())
            .sum();
    let n: usize = st.z.iter().map(Vec::len).sum();
    let in0 = st.z.iter().flatten().filter(|&&k| k == 0).count();
    let beta: Vec<f64> = st.hdp.log_beta.iter().map(|v| v.exp()).collect();
    [
        used.iter().filter(|u| **u).count() as f64,
        switches as f64,
        in0 as f64 / n as f64,
        beta[0],
        beta.iter().copied().fold(0.0, f64::max),
        st.log_pi[0].exp(),
        st.hdp.alpha,
        st.hdp.kappa,
        st.hdp.gamma,
        st.a[0][(0, 0)],
        st.sigma[0][(0, 0)],
        m.iter().sum::<u64>() as f64,
        w.iter().sum::<u64>() as f64,
    ]
}

/// Transition counts where π acts (all steps, or only free steps under a dwell).
fn counts(z: &[Vec<usize>], l: usize, dwell: usize) -> Vec<u64> {
    let mut n = vec![0u64; l * l];
    for zs in z {
        let mut c = 0;
        for w in zs.windows(2) {
            if c + 1 < dwell {
                c += 1;
                continue;
            }
            n[w[0] * l + w[1]] += 1;
            if w[0] != w[1] {
                c = 0;
            }
        }
    }
    n
}

/// Marginal-conditional draws of the test functions.
fn marginal_conditional(s: &Setup, draws: usize, seed: u64) -> Vec<[f64; 13]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let (l, dwell) = (s.params.truncation(), s.params.min_dwell());
    (0..draws)
        .map(|_| {
            let mut st = prior_draw(&mut rng, s);
            st.z = s
                .lengths
                .iter()
                .map(|&n| draw_z(&mut rng, &st, n, dwell))
                .collect();
            let t = st
                .hdp
                .sample_tables(&mut rng, &counts(&st.z, l, dwell))
                .unwrap();
            test_functions(&st, &t.m, &t.w)
        })
        .collect()
}

/// Successive-conditional draws: sweep, record, fresh y.
fn successive_conditional(s: &Setup, iterations: usize, seed: u64) -> Vec<[f64; 13]> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut st = prior_draw(&mut rng, s);
    st.z = s
        .lengths
        .iter()
        .map(|&n| draw_z(&mut rng, &st, n, s.params.min_dwell()))
        .collect();
    st.rng = StdRng::seed_from_u64(seed ^ 0x5eed);
    let mut out = Vec::with_capacity(iterations);
    for _ in 0..iterations {
        let designs = draw_y(&mut rng, &st, s.d, s.params.ar_order());
        let mut chain = Chain::from_state(&designs, &s.params, &s.prior, 0, st).unwrap();
        chain.sweep().unwrap();
        let (m, w) = chain.tables().map(|t| (t.m.clone(), t.w.clone())).unwrap();
        st = chain.into_state();
        out.push(test_functions(&st, &m, &w));
    }
    out
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0),
    )
}

/// Variance of the mean of an autocorrelated series by non-overlapping batch means.
fn batch_mean_var(x: &[f64], batches: usize) -> f64 {
    let b = x.len() / batches;
    let means: Vec<f64> = x
        .chunks_exact(b)
        .map(|c| c.iter().sum::<f64>() / b as f64)
        .collect();
    mean_var(&means).1 / means.len() as f64
}

/// z-scores of the test functions (successive − marginal).
fn geweke_z(s: &Setup, draws: usize, iterations: usize, burn: usize) -> Vec<(f64, f64, f64)> {
    let mc = marginal_conditional(s, draws, 1);
    let sc = successive_conditional(s, iterations + burn, 2);
    (0..NAMES.len())
        .map(|i| {
            let a: Vec<f64> = mc.iter().map(|g| g[i]).collect();
            let b: Vec<f64> = sc[burn..].iter().map(|g| g[i]).collect();
            let (ma, va) = mean_var(&a);
            let (mb, _) = mean_var(&b);
            let vb = batch_mean_var(&b, 50);
            let se = (va / a.len() as f64 + vb).sqrt();
            // A function that is constant in both simulators agrees exactly.
            let z = if se == 0.0 && ma == mb {
                0.0
            } else {
                (mb - ma) / se
            };
            (z, ma, mb)
        })
        .collect()
}

fn assert_geweke(d: usize, dwell: usize, order: usize) {
    let s = setup(d, dwell, order);
    let z = geweke_z(&s, 20_000, 60_000, 1_000);
    let crit = Normal::standard().inverse_cdf(1.0 - 0.01 / (2.0 * NAMES.len() as f64));
    let report: Vec<String> = NAMES
        .iter()
        .zip(&z)
        .map(|(n, (z, a, b))| format!("{n}: z = {z:.2} (marginal {a:.4}, successive {b:.4})"))
        .collect();
    eprintln!(
        "Geweke d = {d}, dwell = {dwell}, order = {order}, |z| ≤ {crit:.2}:\n{}",
        report.join("\n")
    );
    let failed: Vec<&String> = report
        .iter()
        .zip(&z)
        .filter(|(_, (z, _, _))| z.is_nan() || z.abs() > crit)
        .map(|(r, _)| r)
        .collect();
    assert!(failed.is_empty(), "Geweke test failed: {failed:?}");
}

#[test]
fn geweke_sticky_hdp_var_hmm_d1() {
    assert_geweke(1, 1, 1);
}

#[test]
fn geweke_sticky_hdp_gaussian_hmm_d2_min_dwell() {
    assert_geweke(2, 3, 0);
}

#[test]
fn geweke_sticky_hdp_var_hmm_d2_min_dwell() {
    assert_geweke(2, 3, 1);
}
