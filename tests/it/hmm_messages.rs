//! Log-space message passing equals brute-force enumeration on tiny models, and the
//! MNIW posterior equals its closed form.

use nalgebra::DMatrix;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::hmm::messages::{
    backward, emission_logliks, sample_states, viterbi, Emission, Transitions,
};
use spair::hmm::mniw::{MniwPrior, SuffStats};
use spair::hmm::random::log_sum_exp;
use spair::hmm::Design;

fn tiny_model(
    rng: &mut StdRng,
    l: usize,
    d: usize,
    impossible: bool,
) -> (Vec<Emission>, Transitions) {
    let p = d + 1;
    let em = (0..l)
        .map(|_| {
            let a = DMatrix::from_fn(d, p, |_, _| rng.random_range(-0.8..0.8));
            let mut lmat = DMatrix::from_fn(d, d, |i, j| {
                if j < i {
                    rng.random_range(-0.3..0.3)
                } else {
                    0.0
                }
            });
            for i in 0..d {
                lmat[(i, i)] = rng.random_range(0.3..1.5);
            }
            Emission::new(&a, &lmat)
        })
        .collect();
    let mut log_pi = Vec::new();
    for j in 0..l {
        let w: Vec<f64> = (0..l)
            .map(|k| {
                if impossible && k == (j + 1) % l {
                    0.0
                } else {
                    rng.random_range(0.1..1.0)
                }
            })
            .collect();
        let s: f64 = w.iter().sum();
        log_pi.extend(w.iter().map(|v| (v / s).ln()));
    }
    let log_pi0 = vec![-(l as f64).ln(); l];
    (em, Transitions::from_log(l, log_pi, log_pi0))
}

fn brute_force(tr: &Transitions, ll: &[f64], n: usize) -> (f64, Vec<usize>, f64, Vec<f64>) {
    let l = tr.l;
    let total = l.pow(n as u32);
    let mut logs = Vec::with_capacity(total);
    let mut best = (f64::NEG_INFINITY, vec![]);
    for code in 0..total {
        let z: Vec<usize> = (0..n).map(|t| (code / l.pow(t as u32)) % l).collect();
        let mut lp = tr.log_pi0[z[0]] + ll[z[0]];
        for t in 1..n {
            lp += tr.log_pi[z[t - 1] * l + z[t]] + ll[t * l + z[t]];
        }
        if lp > best.0 {
            best = (lp, z.clone());
        }
        logs.push(lp);
    }
    let lse = log_sum_exp(&logs);
    // Marginal of z_0.
    let mut marg0 = vec![f64::NEG_INFINITY; l];
    for (code, lp) in logs.iter().enumerate() {
        let k = code % l;
        marg0[k] = log_sum_exp(&[marg0[k], *lp]);
    }
    let marg0 = marg0.iter().map(|m| (m - lse).exp()).collect();
    (lse, best.1, best.0, marg0)
}

#[test]
fn messages_match_enumeration() {
    let mut rng = StdRng::seed_from_u64(7);
    for (l, d, n, impossible) in [
        (2, 1, 6, false),
        (3, 2, 5, false),
        (3, 2, 6, true),
        (4, 3, 4, false),
    ] {
        let (em, tr) = tiny_model(&mut rng, l, d, impossible);
        let data: Vec<f64> = (0..(n + 1) * d)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let design = Design::from_rows(&data, d, 1, true).unwrap();
        let (mut ll, mut msg) = (Vec::new(), Vec::new());
        emission_logliks(&design, &em, &mut ll);
        let logp = backward(&tr, &ll, n, &mut msg);
        let (bf, bz, bscore, marg0) = brute_force(&tr, &ll, n);
        assert!(
            (logp - bf).abs() < 1e-9,
            "log p(y): messages {logp} vs enumeration {bf}"
        );
        let (vz, vscore) = viterbi(&tr, &ll, n);
        assert_eq!(vz, bz);
        assert!((vscore - bscore).abs() < 1e-9);
        // Forward sampling draws z_0 from its exact marginal.
        let draws = 20000;
        let mut counts = vec![0usize; l];
        let mut z = Vec::new();
        for _ in 0..draws {
            sample_states(&mut rng, &tr, &ll, &msg, n, &mut z).unwrap();
            counts[z[0]] += 1;
            if impossible {
                for w in z.windows(2) {
                    assert_ne!(w[1], (w[0] + 1) % l, "an impossible transition was sampled");
                }
            }
        }
        for k in 0..l {
            let freq = counts[k] as f64 / draws as f64;
            assert!(
                (freq - marg0[k]).abs() < 0.015,
                "state {k}: sampled {freq}, exact {}",
                marg0[k]
            );
        }
    }
}

#[test]
fn emission_matches_gaussian_density() {
    let a = DMatrix::from_row_slice(2, 3, &[0.5, 0.1, 0.2, -0.3, 0.8, -0.1]);
    let sigma = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, 0.3, 0.5]);
    let l = sigma.clone().cholesky().unwrap().l();
    let em = Emission::new(&a, &l);
    let x = [0.4, -1.2, 1.0];
    let y = [0.7, -0.2];
    let mean = &a * nalgebra::DVector::from_row_slice(&x);
    let r = nalgebra::DVector::from_row_slice(&y) - mean;
    let q = (r.transpose() * sigma.clone().try_inverse().unwrap() * &r)[0];
    let expect = -0.5 * (2.0 * (2.0 * std::f64::consts::PI).ln() + sigma.determinant().ln() + q);
    let mut scratch = [0.0; 2];
    assert!((em.loglik(&y, &x, &mut scratch) - expect).abs() < 1e-12);
}

#[test]
fn mniw_posterior_matches_closed_form() {
    let mut rng = StdRng::seed_from_u64(3);
    let (d, p, n) = (2, 3, 40);
    let prior = MniwPrior {
        nu: 5.0,
        s0: DMatrix::from_row_slice(2, 2, &[2.0, 0.2, 0.2, 1.0]),
        m: DMatrix::from_fn(d, p, |i, j| 0.1 * (i + j) as f64),
        k: DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[1.0, 2.0, 0.5])),
    };
    let ybar = DMatrix::from_fn(p, n, |_, _| rng.random_range(-1.0..1.0));
    let y = DMatrix::from_fn(d, n, |_, _| rng.random_range(-1.0..1.0));
    let mut st = SuffStats::zeros(d, p);
    for t in 0..n {
        let yt: Vec<f64> = y.column(t).iter().copied().collect();
        let xt: Vec<f64> = ybar.column(t).iter().copied().collect();
        st.add(&yt, &xt);
    }
    st.symmetrize();
    let post = prior.posterior(&st).unwrap();
    // Closed form with explicit inverses (fine at this size, for checking only).
    let s_xx = &ybar * ybar.transpose() + &prior.k;
    let s_yx = &y * ybar.transpose() + &prior.m * &prior.k;
    let s_yy = &y * y.transpose() + &prior.m * &prior.k * prior.m.transpose();
    let inv = s_xx.clone().try_inverse().unwrap();
    let m_n = &s_yx * &inv;
    let s_cond = &s_yy - &s_yx * &inv * s_yx.transpose() + &prior.s0;
    assert!((&post.m - &m_n).abs().max() < 1e-10);
    assert!((&post.s - &s_cond).abs().max() < 1e-10);
    assert_eq!(post.nu, prior.nu + n as f64);
    // Monte Carlo: E[Σ] = S / (ν − d − 1), E[A] = M_n.
    let draws = 20000;
    let mut mean_sigma = DMatrix::<f64>::zeros(d, d);
    let mut mean_a = DMatrix::<f64>::zeros(d, p);
    for _ in 0..draws {
        let (a, chol) = post.sample(&mut rng).unwrap();
        mean_sigma += chol.l() * chol.l().transpose();
        mean_a += a;
    }
    mean_sigma /= draws as f64;
    mean_a /= draws as f64;
    let expect_sigma = &s_cond / (post.nu - d as f64 - 1.0);
    let rel = (&mean_sigma - &expect_sigma).abs().max() / expect_sigma.abs().max();
    assert!(rel < 0.02, "E[Σ] off by {rel}");
    assert!((&mean_a - &m_n).abs().max() < 0.02);
}

/// log p(z) under the minimum-dwell model, −∞ if z violates it.
fn dwell_log_prior(tr: &Transitions, z: &[usize], dwell: usize) -> f64 {
    let l = tr.l;
    let mut lp = tr.log_pi0[z[0]];
    let mut run = 1;
    for t in 1..z.len() {
        if run < dwell {
            if z[t] != z[t - 1] {
                return f64::NEG_INFINITY;
            }
            run += 1;
        } else {
            lp += tr.log_pi[z[t - 1] * l + z[t]];
            if z[t] != z[t - 1] {
                run = 1;
            }
        }
    }
    lp
}

#[test]
fn dwell_messages_match_enumeration() {
    use spair::hmm::dwell::{backward_dwell, sample_states_dwell, viterbi_dwell};
    let mut rng = StdRng::seed_from_u64(11);
    for (l, d, n, dwell) in [(2, 1, 7, 1), (2, 1, 7, 3), (3, 2, 6, 2), (3, 1, 7, 4)] {
        let (em, tr) = tiny_model(&mut rng, l, d, false);
        let data: Vec<f64> = (0..(n + 1) * d)
            .map(|_| rng.random_range(-2.0..2.0))
            .collect();
        let design = Design::from_rows(&data, d, 1, true).unwrap();
        let (mut ll, mut msg) = (Vec::new(), Vec::new());
        emission_logliks(&design, &em, &mut ll);
        let mut logs = Vec::new();
        let mut best = (f64::NEG_INFINITY, vec![]);
        let mut marg0 = vec![f64::NEG_INFINITY; l];
        for code in 0..l.pow(n as u32) {
            let z: Vec<usize> = (0..n).map(|t| (code / l.pow(t as u32)) % l).collect();
            let lp =
                dwell_log_prior(&tr, &z, dwell) + (0..n).map(|t| ll[t * l + z[t]]).sum::<f64>();
            if lp > best.0 {
                best = (lp, z.clone());
            }
            marg0[z[n - 1]] = log_sum_exp(&[marg0[z[n - 1]], lp]);
            logs.push(lp);
        }
        let lse = log_sum_exp(&logs);
        let logp = backward_dwell(&tr, &ll, n, dwell, &mut msg);
        assert!((logp - lse).abs() < 1e-9, "dwell {dwell}: {logp} vs {lse}");
        let (vz, vs) = viterbi_dwell(&tr, &ll, n, dwell);
        assert!(
            (vs - best.0).abs() < 1e-9,
            "dwell {dwell}: viterbi {vs} vs {}",
            best.0
        );
        assert_eq!(vz, best.1);
        let draws = 20000;
        let mut counts = vec![0usize; l];
        let mut z = Vec::new();
        let mut nc = vec![0u64; l * l];
        for _ in 0..draws {
            sample_states_dwell(&mut rng, &tr, &ll, &msg, n, dwell, &mut z, &mut nc).unwrap();
            assert!(
                dwell_log_prior(&tr, &z, dwell).is_finite(),
                "sampled a sequence violating the dwell"
            );
            counts[z[n - 1]] += 1;
        }
        for k in 0..l {
            let exact = (marg0[k] - lse).exp();
            let freq = counts[k] as f64 / draws as f64;
            assert!(
                (freq - exact).abs() < 0.015,
                "dwell {dwell} state {k}: {freq} vs {exact}"
            );
        }
    }
}
