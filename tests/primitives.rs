//! Movement primitives on synthetic demonstrations: reproduction, generalisation,
//! temporal scaling, Cartesian orientation and the learning of several demos.

use spair::primitive::cartesian::{quat_from_xyzw, rotation_error};
use spair::primitive::learn::fit_dmp;
use spair::primitive::{
    CartesianDmp, Demo, DmpParams, FitMethod, MovementPrimitive, PoseDemo, RolloutSpec,
};
use spair::signal::TimeSeries;
use std::f64::consts::PI;

/// Minimum-jerk profile on [0, 1].
fn minjerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// A 3-DoF demo of duration `tt` with `n` samples: a monotone reach from 0 to 1,
/// a reach with a wiggle, and an out-and-back motion (start = goal).
fn demo(n: usize, tt: f64, goal0: f64) -> Demo {
    let time: Vec<f64> = (0..n).map(|k| tt * k as f64 / (n - 1) as f64).collect();
    let mut pos = Vec::new();
    for &t in &time {
        let s = t / tt;
        pos.push(goal0 * minjerk(s));
        pos.push(
            -0.5 + 1.5 * minjerk(s) + 0.2 * (2.0 * PI * s).sin() * minjerk(s) * (1.0 - minjerk(s)),
        );
        pos.push(0.3 * (PI * minjerk(s)).sin().powi(2));
    }
    Demo::new(time, 3, pos).expect("valid demo")
}

fn ranges(d: &Demo) -> Vec<f64> {
    (0..d.dim)
        .map(|k| {
            let c = d.channel(k);
            c.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - c.iter().cloned().fold(f64::INFINITY, f64::min)
        })
        .collect()
}

/// RMSE per DoF of a rollout (same sampling as the demo) against the demo.
fn rmse(d: &Demo, rollout: &[f64]) -> Vec<f64> {
    let n = d.time.len();
    (0..d.dim)
        .map(|k| {
            let s: f64 = (0..n)
                .map(|t| (d.positions[t * d.dim + k] - rollout[t * d.dim + k]).powi(2))
                .sum();
            (s / n as f64).sqrt()
        })
        .collect()
}

#[test]
fn dmp_reproduces_its_demonstration() {
    let d = demo(201, 2.0, 1.0);
    for fit in [FitMethod::Ridge { lambda: 1e-6 }, FitMethod::Lwr] {
        let params = DmpParams {
            fit,
            ..DmpParams::default()
        };
        let dmp = fit_dmp(std::slice::from_ref(&d), &params).expect("fit");
        let r = dmp.rollout_default(0.01).expect("rollout");
        assert_eq!(r.time.len(), d.time.len());
        let e = rmse(&d, &r.position);
        let rg = ranges(&d);
        let last = r.row(r.time.len() - 1);
        for k in 0..3 {
            println!(
                "{fit:?} dof {k}: rmse {:.2e} ({:.3} %), end err {:.2e}",
                e[k],
                100.0 * e[k] / rg[k],
                (last[k] - dmp.goal[k]).abs()
            );
            assert!(
                e[k] < 0.02 * rg[k],
                "{fit:?} dof {k}: rmse {} range {}",
                e[k],
                rg[k]
            );
            assert!(
                (last[k] - dmp.goal[k]).abs() < 1e-3 * rg[k],
                "{fit:?} dof {k}: end {} goal {}",
                last[k],
                dmp.goal[k]
            );
        }
    }
}
