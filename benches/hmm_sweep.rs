//! The sticky HDP-VAR-HMM Gibbs sweep, d = 6, r = 1 with affine term (p = 7).
//!
//! - `gibbs_sweep_d6_r1`: one full sweep (z, θ, tables, concentrations, β, π) on
//!   one thread for T ∈ {1e3, 1e4, 1e5} in one sequence and for 10 × 600 samples
//!   (the pyhsmm comparison of docs/speed.md), L ∈ {10, 20, 40}; throughput in
//!   (sample, state) pairs, so criterion's "elem/s" is the reciprocal of the time
//!   per pair.
//! - `sweep_stages_d6_L20`: the stages of one sweep on one 10 000-sample sequence,
//!   L = 20, one thread, each with the sampler's own code: emission
//!   log-likelihoods, scaled backward messages, forward sampling, the whole z step,
//!   the θ sufficient statistics, the θ draws (MNIW posterior, draw, prior density,
//!   emission bank) and the HDP draws (tables, concentrations, β, π).
//! - `z_step_d6_L20`: the z step against the implementations before the
//!   states-contiguous bank (per-pair `Emission::loglik`, row-wise log-space
//!   backward sums, two exponentials per weight when sampling), in the same run.
//!
//! The z step's kernels (`spair::hmm::kernels`) vectorise only at opt-level 3 (the
//! release profile); docs/speed.md builds this bench with
//! `CARGO_PROFILE_DEV_OPT_LEVEL=3 cargo test --bench hmm_sweep --no-run` and runs the
//! binary with `--bench`.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use rand::rngs::StdRng;
use rand::SeedableRng;
use spair::hmm::hdp::HdpState;
use spair::hmm::messages::{
    backward_into, backward_rowwise, backward_scaled, emission_logliks, sample_states_into,
    sample_states_scaled, Emission, EmissionBank, MessageScratch, Transitions,
};
use spair::hmm::random::sample_log_weights;
use spair::hmm::sampler::{data_prior, sufficient_stats, Chain};
use spair::hmm::synthetic::switching_var;
use spair::hmm::{Design, HdpVarHmmParams};
use std::time::Duration;

fn designs(sequences: usize, t: usize) -> Vec<Design> {
    (0..sequences)
        .map(|i| {
            let seq = switching_var(1 + i as u64, t + 1, 6, 5, 50, 400);
            Design::from_rows(&seq.data, 6, 1, true).expect("design")
        })
        .collect()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

fn sweep(c: &mut Criterion) {
    let mut group = c.benchmark_group("gibbs_sweep_d6_r1");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1));
    let sets = [(1usize, 1_000usize), (1, 10_000), (1, 100_000), (10, 600)];
    for &(n_seq, t) in &sets {
        let designs = designs(n_seq, t);
        for &l in &[10usize, 20, 40] {
            if n_seq > 1 && l != 20 {
                continue;
            }
            let params = HdpVarHmmParams::default()
                .truncation(l)
                .seed(3)
                .check()
                .expect("params");
            let prior = data_prior(&designs, &params).expect("prior");
            let mut chain = Chain::new(&designs, &params, &prior, 0).expect("chain");
            group.throughput(Throughput::Elements((n_seq * t * l) as u64));
            // Several sequences are sampled in parallel in the z step: also on two threads.
            let threads: &[usize] = if n_seq > 1 { &[1, 2] } else { &[1] };
            for &th in threads {
                let name = if th == 1 {
                    format!("{n_seq}x{t}")
                } else {
                    format!("{n_seq}x{t}_{th}threads")
                };
                let id = BenchmarkId::new(format!("L{l}"), name);
                group.bench_function(id, |b| {
                    pool(th).install(|| b.iter(|| chain.sweep().expect("sweep")))
                });
            }
        }
    }
    group.finish();
}

/// The previous sampling step: weights exponentiated twice per draw.
fn sample_states_baseline(
    rng: &mut StdRng,
    tr: &Transitions,
    ll: &[f64],
    msg: &[f64],
    n: usize,
    z: &mut Vec<usize>,
) {
    let l = tr.l;
    z.clear();
    let mut w = vec![0.0; l];
    for t in 0..n {
        for k in 0..l {
            let prior = if t == 0 {
                tr.log_pi0[k]
            } else {
                tr.log_pi[z[t - 1] * l + k]
            };
            w[k] = prior + ll[t * l + k] + msg[(t + 1) * l + k];
        }
        z.push(sample_log_weights(rng, &w).expect("weights"));
    }
}

/// Emissions and transitions of a fitted-looking model: a few sweeps of a chain.
fn z_step_inputs(design: &[Design], l: usize) -> (Vec<Emission>, Transitions) {
    let params = HdpVarHmmParams::default().truncation(l).seed(5);
    let fit =
        spair::hmm::fit(design, &params.iterations(3).burn_in(1).chains(1), || {}).expect("fit");
    let em = (0..l)
        .map(|k| {
            let chol = fit.model.sigma[k].clone().cholesky().expect("SPD").l();
            Emission::new(&fit.model.a[k], &chol)
        })
        .collect();
    let tr = Transitions::from_log(l, fit.model.log_pi.clone(), fit.model.log_pi0.clone());
    (em, tr)
}

fn z_step(c: &mut Criterion) {
    let (t, l) = (10_000usize, 20usize);
    let design = designs(1, t);
    let (em, tr) = z_step_inputs(&design, l);
    let d = &design[0];
    let mut group = c.benchmark_group("z_step_d6_L20");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(4))
        .warm_up_time(Duration::from_secs(1))
        .throughput(Throughput::Elements((d.n * l) as u64));
    let (mut ll, mut msg, mut z) = (Vec::new(), Vec::new(), Vec::new());
    let mut rng = StdRng::seed_from_u64(1);
    group.bench_function("previous", |b| {
        b.iter(|| {
            emission_logliks(d, &em, &mut ll);
            backward_rowwise(&tr, &ll, d.n, &mut msg);
            sample_states_baseline(&mut rng, &tr, &ll, &msg, d.n, &mut z);
        })
    });
    let mut bank = EmissionBank::default();
    bank.set(&em);
    let (mut scratch, mut em_scratch) = (MessageScratch::default(), Vec::new());
    group.bench_function("batched", |b| {
        b.iter(|| {
            bank.fill(d, &mut ll, &mut em_scratch);
            backward_into(&tr, &ll, d.n, &mut msg, &mut scratch);
            sample_states_into(&mut rng, &tr, &ll, &msg, d.n, &mut z, &mut scratch)
                .expect("sample");
        })
    });
    let mut e = Vec::new();
    group.bench_function("batched_scaled", |b| {
        b.iter(|| {
            bank.fill(d, &mut ll, &mut em_scratch);
            backward_scaled(&tr, &ll, d.n, &mut msg, &mut e, &mut scratch).expect("scaled");
            sample_states_scaled(&mut rng, &tr, &e, &msg, d.n, &mut z, &mut scratch)
                .expect("sample");
        })
    });
    group.bench_function("backward_scaled", |b| {
        b.iter(|| backward_scaled(&tr, &ll, d.n, &mut msg, &mut e, &mut scratch))
    });
    group.bench_function("emissions_previous", |b| {
        b.iter(|| emission_logliks(d, &em, &mut ll))
    });
    group.bench_function("emissions_batched", |b| {
        b.iter(|| bank.fill(d, &mut ll, &mut em_scratch))
    });
    group.bench_function("backward_previous", |b| {
        b.iter(|| backward_rowwise(&tr, &ll, d.n, &mut msg))
    });
    group.bench_function("backward_batched", |b| {
        b.iter(|| backward_into(&tr, &ll, d.n, &mut msg, &mut scratch))
    });
    group.finish();
}

/// The stages of one sweep, each with the sampler's code, on one thread.
fn stages(c: &mut Criterion) {
    let (t, l) = (10_000usize, 20usize);
    let designs = designs(1, t);
    let (em, tr) = z_step_inputs(&designs, l);
    let d = &designs[0];
    let mut group = c.benchmark_group("sweep_stages_d6_L20");
    group
        .sample_size(20)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_secs(1))
        .throughput(Throughput::Elements((d.n * l) as u64));
    let mut bank = EmissionBank::default();
    bank.set(&em);
    let (mut ll, mut msg, mut e, mut z) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let (mut ws, mut em_scratch) = (MessageScratch::default(), Vec::new());
    let mut rng = StdRng::seed_from_u64(1);
    bank.fill(d, &mut ll, &mut em_scratch);
    backward_scaled(&tr, &ll, d.n, &mut msg, &mut e, &mut ws).expect("scaled");
    sample_states_scaled(&mut rng, &tr, &e, &msg, d.n, &mut z, &mut ws).expect("sample");
    group.bench_function("emissions", |b| {
        b.iter(|| bank.fill(d, &mut ll, &mut em_scratch))
    });
    group.bench_function("backward", |b| {
        b.iter(|| backward_scaled(&tr, &ll, d.n, &mut msg, &mut e, &mut ws))
    });
    let mut zs = Vec::new();
    group.bench_function("forward", |b| {
        b.iter(|| sample_states_scaled(&mut rng, &tr, &e, &msg, d.n, &mut zs, &mut ws))
    });
    group.bench_function("z_step", |b| {
        b.iter(|| {
            bank.fill(d, &mut ll, &mut em_scratch);
            backward_scaled(&tr, &ll, d.n, &mut msg, &mut e, &mut ws).expect("scaled");
            sample_states_scaled(&mut rng, &tr, &e, &msg, d.n, &mut zs, &mut ws)
        })
    });
    let labels = vec![z];
    group.bench_function("stats", |b| {
        b.iter(|| sufficient_stats(&designs, &labels, l))
    });
    let params = HdpVarHmmParams::default()
        .truncation(l)
        .check()
        .expect("params");
    let prior = data_prior(&designs, &params).expect("prior");
    let stats = sufficient_stats(&designs, &labels, l);
    group.bench_function("theta_draws", |b| {
        b.iter(|| {
            let mut em = Vec::with_capacity(l);
            let mut log_prior = 0.0;
            for st in &stats {
                let (a, chol) = prior.posterior(st)?.sample(&mut rng)?;
                log_prior += prior.log_density(&a, &chol);
                em.push(Emission::new(&a, &chol.l()));
            }
            bank.set(&em);
            Ok::<f64, spair::hmm::NumericsError>(log_prior)
        })
    });
    let mut n = vec![0u64; l * l];
    for w in labels[0].windows(2) {
        n[w[0] * l + w[1]] += 1;
    }
    let hdp = HdpState {
        log_beta: vec![-(l as f64).ln(); l],
        alpha: 1.0,
        kappa: 50.0,
        gamma: 1.0,
    };
    group.bench_function("hdp_draws", |b| {
        b.iter(|| {
            let mut h = hdp.clone();
            let tables = h.sample_tables(&mut rng, &n)?;
            h.sample_concentrations(
                &mut rng,
                &n,
                &tables,
                params.alpha_kappa_prior(),
                params.gamma_prior(),
                params.rho_prior(),
            )?;
            h.sample_beta(&mut rng, &tables)?;
            h.sample_pi(&mut rng, &n)
        })
    });
    group.finish();
}

criterion_group!(benches, stages, z_step, sweep);
criterion_main!(benches);
