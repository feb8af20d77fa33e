//! DMP benchmarks: fitting a 1000-sample, 10-DoF demonstration with 50 basis
//! functions, and a 10-D rollout of 1 s at 1 ms and at 0.1 ms steps.
//!
//! Reference point: movement_primitives' pure-Python DMP rollout of the same size
//! (10-D, 1 s, 0.1 ms step) takes 0.58 s.

use criterion::{criterion_group, criterion_main, Criterion};
use spair::primitive::learn::fit_dmp;
use spair::primitive::{Demo, DmpParams, DmpValidParams, FitMethod};
use std::hint::black_box;

fn demo(n: usize, dof: usize) -> Demo {
    let time: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
    let mut pos = Vec::with_capacity(n * dof);
    for &t in &time {
        let s = t * t * t * (10.0 - 15.0 * t + 6.0 * t * t);
        for d in 0..dof {
            let a = 0.5 + 0.1 * d as f64;
            pos.push(a * s + 0.05 * (std::f64::consts::PI * (d + 1) as f64 * t).sin());
        }
    }
    Demo::new(time, dof, pos).expect("valid demo")
}

fn benches(c: &mut Criterion) {
    let d = demo(1000, 10);
    let ridge = DmpValidParams::default();
    let lwr = DmpParams::default()
        .fit(FitMethod::Lwr)
        .check()
        .expect("valid parameters");
    c.bench_function("fit ridge 1000x10 N=50", |b| {
        b.iter(|| fit_dmp(black_box(std::slice::from_ref(&d)), &ridge))
    });
    c.bench_function("fit lwr 1000x10 N=50", |b| {
        b.iter(|| fit_dmp(black_box(std::slice::from_ref(&d)), &lwr))
    });
    let dmp = fit_dmp(std::slice::from_ref(&d), &ridge).expect("fit");
    for (name, dt) in [
        ("rollout 10-D 1 s dt=1ms", 1e-3),
        ("rollout 10-D 1 s dt=0.1ms", 1e-4),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| dmp.rollout(black_box(&dmp.start), black_box(&dmp.goal), 1.0, dt))
        });
    }
}

criterion_group!(primitives, benches);
criterion_main!(primitives);
