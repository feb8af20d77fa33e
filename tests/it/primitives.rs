//! Movement primitives on synthetic demonstrations: reproduction, generalisation,
//! temporal scaling, Cartesian orientation and the learning of several demos.

use spair::primitive::cartesian::{quat_from_xyzw, rotation_error};
use spair::primitive::learn::fit_dmp;
use spair::primitive::{
    CartesianDmp, Demo, DmpParams, DmpValidParams, FitMethod, MovementPrimitive, PoseDemo,
    RolloutSpec,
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
        let params = DmpParams::default().fit(fit).check().unwrap();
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

#[test]
fn shifted_goal_does_not_overshoot() {
    let d = demo(201, 2.0, 1.0);
    let dmp = fit_dmp(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
    let mut goal = dmp.goal.clone();
    goal[0] = 1.5;
    let r = dmp
        .rollout(&dmp.start, &goal, dmp.tau, 0.01)
        .expect("rollout");
    let y: Vec<f64> = (0..r.time.len()).map(|t| r.row(t)[0]).collect();
    let tol = 1e-3 * 1.5;
    // The demo is monotone from 0 to 1 (no overshoot of its own).
    assert!(
        y.iter().all(|v| *v >= -tol && *v <= 1.5 + tol),
        "left [0, 1.5]"
    );
    assert!(y.windows(2).all(|w| w[1] >= w[0] - tol), "not monotone");
    assert!((y[y.len() - 1] - 1.5).abs() < tol);
    // The trajectory is the demonstration scaled by 1.5 (linearity of the DMP).
    for (t, v) in y.iter().enumerate() {
        assert!((v - 1.5 * d.positions[t * 3]).abs() < 0.02 * 1.5);
    }
}

#[test]
fn temporal_scaling_changes_duration_not_path() {
    let d = demo(201, 2.0, 1.0);
    let dmp = fit_dmp(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
    let fast = dmp
        .rollout(&dmp.start, &dmp.goal, 2.0, 0.01)
        .expect("rollout");
    let slow = dmp
        .rollout(&dmp.start, &dmp.goal, 5.0, 0.025)
        .expect("rollout");
    assert_eq!(fast.time.len(), slow.time.len());
    assert!((slow.time[slow.time.len() - 1] - 5.0).abs() < 1e-12);
    assert!((fast.time[fast.time.len() - 1] - 2.0).abs() < 1e-12);
    for (a, b) in fast.position.iter().zip(&slow.position) {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }
    // Velocities scale with 1/τ.
    let k = fast.time.len() / 2;
    for dof in 0..3 {
        let (vf, vs) = (fast.velocity[k * 3 + dof], slow.velocity[k * 3 + dof]);
        assert!((vf * 2.0 - vs * 5.0).abs() < 1e-9 * (1.0 + vf.abs()));
    }
    // A rollout whose dt does not divide τ still ends exactly at τ.
    let odd = dmp
        .rollout(&dmp.start, &dmp.goal, 1.234, 0.01)
        .expect("rollout");
    assert!((odd.time[odd.time.len() - 1] - 1.234).abs() < 1e-12);
    assert_eq!(odd.time.len(), 125);
}

#[test]
fn several_demos_give_one_primitive_with_spread() {
    let demos = vec![
        demo(151, 1.5, 0.8),
        demo(201, 2.0, 1.0),
        demo(301, 2.5, 1.2),
    ];
    let dmp = fit_dmp(&demos, &DmpValidParams::default()).expect("fit");
    assert!((dmp.tau - 2.0).abs() < 1e-12);
    assert!((dmp.goal[0] - 1.0).abs() < 1e-12);
    // All three are time- and amplitude-scaled copies of one movement: the primitive
    // reproduces the middle one.
    let r = dmp
        .rollout(
            &demos[1].positions[..3],
            &demos[1].positions[600..],
            2.0,
            0.01,
        )
        .expect("rollout");
    let e = rmse(&demos[1], &r.position);
    let rg = ranges(&demos[1]);
    for k in 0..3 {
        assert!(e[k] < 0.02 * rg[k], "dof {k}: {} vs {}", e[k], rg[k]);
    }
    // Out-and-back DoF 2 is not goal-scaled, the reaches are.
    assert_eq!(dmp.goal_scaled, vec![true, true, false]);
}

#[test]
fn ridge_fits_better_than_lwr() {
    let d = demo(201, 2.0, 1.0);
    let err = |fit| {
        let dmp = fit_dmp(
            std::slice::from_ref(&d),
            &DmpParams::default().fit(fit).check().unwrap(),
        )
        .expect("fit");
        let r = dmp.rollout_default(0.01).expect("rollout");
        rmse(&d, &r.position).iter().sum::<f64>()
    };
    assert!(err(FitMethod::Ridge { lambda: 1e-6 }) < err(FitMethod::Lwr));
}

#[test]
fn bad_parameters_and_rollouts_are_errors() {
    let d = demo(51, 1.0, 1.0);
    let err = DmpParams::default().n_basis(1).check().unwrap_err();
    assert!(err.to_string().contains("n_basis"), "{err}");
    let err = DmpParams::default().alpha_z(f64::NAN).check().unwrap_err();
    assert!(err.to_string().contains("alpha_z"), "{err}");
    let err = DmpParams::default()
        .fit(FitMethod::Ridge { lambda: -1.0 })
        .check()
        .unwrap_err();
    assert!(err.to_string().contains("lambda"), "{err}");
    // The defaults are valid, and a model file with a bad value is refused.
    let ok = DmpParams::default().check().unwrap();
    assert_eq!(ok, DmpValidParams::default());
    let mut json = serde_json::to_value(&ok).unwrap();
    json["n_basis"] = serde_json::json!(0);
    let back = serde_json::from_value::<DmpValidParams>(json).unwrap_err();
    assert!(back.to_string().contains("n_basis"), "{back}");
    assert!(fit_dmp(&[], &DmpValidParams::default()).is_err());
    let dmp = fit_dmp(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
    assert!(dmp.rollout(&[0.0], &dmp.goal, 1.0, 0.01).is_err());
    assert!(dmp.rollout(&dmp.start, &dmp.goal, -1.0, 0.01).is_err());
    assert!(dmp.rollout(&dmp.start, &dmp.goal, 1.0, 0.0).is_err());
    assert!(dmp
        .rollout(&dmp.start, &[f64::NAN, 0.0, 0.0], 1.0, 0.01)
        .is_err());
    assert!(Demo::new(vec![0.0, 1.0], 1, vec![0.0, 1.0]).is_err());
    assert!(Demo::new(vec![0.0, 1.0, 1.0], 1, vec![0.0, 1.0, 2.0]).is_err());
}

/// A pose demo: a straight min-jerk reach and a min-jerk rotation of `angle` about
/// `axis`, both on the same time profile.
fn pose_demo(n: usize, tt: f64, angle: f64) -> PoseDemo {
    let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.3, -0.5, 0.8));
    let q0 = nalgebra::UnitQuaternion::from_euler_angles(0.2, -0.1, 0.4);
    let time: Vec<f64> = (0..n).map(|k| tt * k as f64 / (n - 1) as f64).collect();
    let mut pos = Vec::new();
    let mut ori = Vec::new();
    for &t in &time {
        let s = minjerk(t / tt);
        pos.push([0.5 + 0.2 * s, -0.3 + 0.4 * s, 0.1 + 0.1 * s]);
        let q = nalgebra::UnitQuaternion::from_axis_angle(&axis, angle * s) * q0;
        let c = q.coords;
        // Flip every other sample's sign: the demo must make them continuous.
        let sg = if ori.len() % 2 == 0 { 1.0 } else { -1.0 };
        ori.push([sg * c[0], sg * c[1], sg * c[2], sg * c[3]]);
    }
    PoseDemo::new(time, pos, ori).expect("valid pose demo")
}

/// First index at which `progress` reaches 0.5.
fn half_way(progress: &[f64]) -> usize {
    progress
        .iter()
        .position(|p| *p >= 0.5)
        .unwrap_or(progress.len())
}

#[test]
fn cartesian_dmp_keeps_unit_quaternions_and_sync() {
    let d = pose_demo(201, 2.0, 1.5);
    let c = CartesianDmp::fit(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
    let p0 = d.position[0];
    let p1 = d.position[200];
    let q0 = d.orientation[0];
    let q1 = d.orientation[200];
    for tau in [2.0, 4.0] {
        let r = c.rollout(&p0, &q0, &p1, &q1, tau, 0.01).expect("rollout");
        for q in &r.orientation {
            let n = q.iter().map(|v| v * v).sum::<f64>().sqrt();
            assert!((n - 1.0).abs() < 1e-12, "norm {n}");
        }
        let qs = quat_from_xyzw(&q0).expect("q");
        let qg = quat_from_xyzw(&q1).expect("q");
        let total = rotation_error(&qg, &qs).norm();
        let rot: Vec<f64> = r
            .orientation
            .iter()
            .map(|q| rotation_error(&quat_from_xyzw(q).expect("q"), &qs).norm() / total)
            .collect();
        let dist = |a: &[f64; 3], b: &[f64; 3]| {
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
        };
        let lin: Vec<f64> = r
            .position
            .iter()
            .map(|p| dist(p, &p0) / dist(&p1, &p0))
            .collect();
        let (hr, hl) = (half_way(&rot), half_way(&lin));
        println!(
            "tau {tau}: orientation half-way at phase {:.4}, position at {:.4}",
            r.phase[hr], r.phase[hl]
        );
        assert!(
            hr.abs_diff(hl) <= 1,
            "orientation half-way at {hr}, position at {hl}"
        );
        // Reproduction: the orientation follows the demo's own profile.
        if tau == 2.0 {
            for (k, q) in r.orientation.iter().enumerate() {
                let e = rotation_error(
                    &quat_from_xyzw(q).expect("q"),
                    &quat_from_xyzw(&d.orientation[k]).expect("q"),
                );
                assert!(e.norm() < 0.02 * total, "sample {k}: {} rad off", e.norm());
            }
        }
        let end = quat_from_xyzw(&r.orientation[r.orientation.len() - 1]).expect("q");
        assert!(rotation_error(&qg, &end).norm() < 1e-3 * total);
    }
}

/// A time series with joint columns `a`, `b` and a pose `x,y,z,qx,qy,qz,qw`.
fn series(n: usize, tt: f64) -> TimeSeries {
    let j = demo(n, tt, 1.0);
    let p = pose_demo(n, tt, 0.8);
    let cols: Vec<String> = ["a", "b", "x", "y", "z", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut data = Vec::new();
    for t in 0..n {
        data.extend_from_slice(&j.positions[t * 3..t * 3 + 2]);
        data.extend_from_slice(&p.position[t]);
        data.extend_from_slice(&p.orientation[t]);
    }
    TimeSeries::new(j.time.clone(), cols, data).expect("series")
}

#[test]
fn movement_primitive_rolls_out_joint_and_pose_together() {
    let segs = vec![series(101, 1.0), series(151, 1.5)];
    let joint = vec!["a".to_string(), "b".to_string()];
    let cart: Vec<String> = ["x", "y", "z", "qx", "qy", "qz", "qw"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let m = MovementPrimitive::learn(&segs, &joint, Some(&cart), &DmpValidParams::default())
        .expect("learn");
    assert_eq!(m.columns.len(), 9);
    assert_eq!(m.stats.count, 2);
    assert!((m.stats.duration_mean - 1.25).abs() < 1e-12);
    assert!((m.stats.duration_std - (0.125f64).sqrt()).abs() < 1e-12);
    let r = m.rollout(&RolloutSpec::default()).expect("rollout");
    assert!((r.time[r.time.len() - 1] - 1.25).abs() < 1e-12);
    let last = r.row(r.time.len() - 1);
    for (k, (v, g)) in last.iter().zip(&m.stats.goal_mean).enumerate() {
        assert!((v - g).abs() < 1e-3, "column {k}: {v} vs goal {g}");
    }
    let wrong = RolloutSpec {
        start: Some(vec![0.0; 3]),
        ..RolloutSpec::default()
    };
    assert!(m.rollout(&wrong).is_err());
    let zero_q = RolloutSpec {
        goal: Some(vec![0.0; 9]),
        ..RolloutSpec::default()
    };
    assert!(m.rollout(&zero_q).is_err());
    // Missing column.
    let bad = vec!["nope".to_string()];
    assert!(MovementPrimitive::learn(&segs, &bad, None, &DmpValidParams::default()).is_err());
}

/// Write a demo with joint columns `a,b` and a pose, states 0 / 1 for 50 / 40 rows.
fn write_cli_demo(dir: &std::path::Path, labels: &std::path::Path, name: &str, scale: f64) {
    let mut demo = String::from("time,a,b,x,y,z,qx,qy,qz,qw,extra\n");
    let mut lab = String::from("time,state\n");
    for k in 0..90usize {
        let t = k as f64 * 0.02;
        let (st, s) = if k < 50 {
            (0, minjerk(k as f64 / 50.0))
        } else {
            (1, minjerk((k - 50) as f64 / 40.0))
        };
        let (a, b) = if st == 0 {
            (scale * s, 0.0)
        } else {
            (scale, -0.3 * s)
        };
        let ang = if st == 0 { 0.6 * s } else { 0.6 - 0.3 * s };
        let (qz, qw) = ((ang / 2.0).sin(), (ang / 2.0).cos());
        demo.push_str(&format!(
            "{t},{a},{b},{},{},0.2,0,0,{qz},{qw},7\n",
            0.4 + 0.1 * a,
            0.1 * b
        ));
        lab.push_str(&format!("{t},{st}\n"));
    }
    std::fs::write(dir.join(format!("{name}.csv")), demo).expect("write demo");
    std::fs::write(labels.join(format!("{name}.labels.csv")), lab).expect("write labels");
}

fn spair(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(args)
        .output()
        .expect("run spair")
}

#[test]
fn cli_learn_rollout_graph_end_to_end() {
    let dir = tempfile::tempdir().expect("tempdir");
    let labels = dir.path().join("labels");
    std::fs::create_dir(&labels).expect("mkdir");
    write_cli_demo(dir.path(), &labels, "d1", 1.0);
    write_cli_demo(dir.path(), &labels, "d2", 1.2);
    let p = |s: &str| dir.path().join(s).display().to_string();
    let (d1, d2, lab, imp) = (
        p("d1.csv"),
        p("d2.csv"),
        labels.display().to_string(),
        p("imp.json"),
    );
    let out = spair(&[
        "primitives",
        "learn",
        &d1,
        &d2,
        "--labels",
        &lab,
        "--columns",
        "a,b",
        "--cartesian",
        "x,y,z,qx,qy,qz,qw",
        "--basis",
        "30",
        "--out",
        &imp,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&imp).expect("imp.json");
    assert!(text.contains("spair.imp_library") && text.contains("\"n_basis\": 30"));

    let traj = p("traj.csv");
    let out = spair(&[
        "primitives",
        "rollout",
        &imp,
        "--primitive",
        "1",
        "--goal",
        "1.1,-0.4,0.51,-0.04,0.2,0,0,0.1,0.995",
        "--duration",
        "1.5",
        "--dt",
        "0.01",
        "--out",
        &traj,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = std::fs::read_to_string(&traj).expect("traj");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("time,a,b,x,y,z,qx,qy,qz,qw"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().expect("number")).collect())
        .collect();
    assert_eq!(rows.len(), 151);
    let last = &rows[150];
    assert!((last[0] - 1.5).abs() < 1e-12);
    assert!((last[2] + 0.4).abs() < 1e-3, "b ends at {}", last[2]);
    for r in &rows {
        let n = (r[6] * r[6] + r[7] * r[7] + r[8] * r[8] + r[9] * r[9]).sqrt();
        assert!((n - 1.0).abs() < 1e-9);
    }

    for ext in ["svg", "dot"] {
        let g = p(&format!("graph.{ext}"));
        let out = spair(&["primitives", "graph", &imp, "--out", &g]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s = std::fs::read_to_string(&g).expect("graph");
        assert!(
            s.contains("B0") && s.contains("B1") && s.contains("2 (100%)"),
            "{s}"
        );
    }

    // Errors: unknown primitive, unknown graph format, missing label file.
    let out = spair(&[
        "primitives",
        "rollout",
        &imp,
        "--primitive",
        "5",
        "--out",
        &traj,
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no primitive 5"));
    let out = spair(&["primitives", "graph", &imp, "--out", &p("g.png")]);
    assert!(!out.status.success());
    std::fs::remove_file(labels.join("d2.labels.csv")).expect("rm");
    let out = spair(&[
        "primitives",
        "learn",
        &d1,
        &d2,
        "--labels",
        &lab,
        "--columns",
        "a",
        "--out",
        &imp,
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("d2.labels.csv") && err.contains("not found"),
        "{err}"
    );
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]

    /// The transformation system is linear and the forcing term scales with
    /// `g − y_0`: a goal-scaled DoF rolled out to any start/goal is the default
    /// rollout mapped affinely, and every rollout ends at its goal.
    #[test]
    fn rollouts_scale_affinely_with_start_and_goal(
        y0 in -2.0f64..2.0, amp in 0.2f64..3.0, sign in proptest::bool::ANY, tau in 0.5f64..4.0
    ) {
        let d = demo(101, 1.0, 1.0);
        let dmp = fit_dmp(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
        let g = y0 + if sign { amp } else { -amp };
        let mut start = dmp.start.clone();
        let mut goal = dmp.goal.clone();
        start[0] = y0;
        goal[0] = g;
        let dt = tau / 100.0;
        let r = dmp.rollout(&start, &goal, tau, dt).expect("rollout");
        let base = dmp.rollout_default(0.01).expect("rollout");
        proptest::prop_assert_eq!(r.time.len(), base.time.len());
        let k = (g - y0) / (dmp.goal[0] - dmp.start[0]);
        for t in 0..r.time.len() {
            let expect = y0 + k * (base.row(t)[0] - dmp.start[0]);
            proptest::prop_assert!((r.row(t)[0] - expect).abs() < 1e-9 * (1.0 + k.abs()));
        }
        let last = r.row(r.time.len() - 1)[0];
        proptest::prop_assert!((last - g).abs() < 1e-3 * amp);
    }
}

#[test]
fn building_blocks_are_exact_where_they_should_be() {
    use spair::primitive::learn::derivatives;
    use spair::primitive::{CanonicalSystem, GaussianBasis};
    // Three-point differences are exact for a parabola, even on a non-uniform grid.
    let t = vec![0.0, 0.1, 0.25, 0.3, 0.5, 0.9];
    let y: Vec<f64> = t.iter().map(|t| 3.0 * t * t - 2.0 * t + 1.0).collect();
    let (dy, ddy) = derivatives(&t, &y);
    for (k, t) in t.iter().enumerate() {
        assert!((dy[k] - (6.0 * t - 2.0)).abs() < 1e-12, "dy at {t}");
        assert!((ddy[k] - 6.0).abs() < 1e-9, "ddy at {t}");
    }
    // Normalised features sum to the phase; centres evenly spaced in time.
    let b = GaussianBasis::new(20, 100f64.ln());
    let canon = CanonicalSystem::new(100f64.ln());
    let mut f = vec![0.0; 20];
    for x in [1.0, 0.5, 0.1, 0.01, 1e-4] {
        b.features(x, &mut f);
        assert!((f.iter().sum::<f64>() - x).abs() < 1e-12 * x.max(1e-300));
    }
    for (i, c) in b.centres.iter().enumerate() {
        let t = canon.time_of_phase(*c, 2.0);
        assert!((t - 2.0 * i as f64 / 19.0).abs() < 1e-12);
    }
    assert!((canon.phase(2.0, 2.0) - 0.01).abs() < 1e-15);
    // Rotation error: 2 log(a * b̄) is the rotation vector b -> a, shortest path.
    let axis = nalgebra::Vector3::z_axis();
    let a = nalgebra::UnitQuaternion::from_axis_angle(&axis, 0.7);
    let b0 = nalgebra::UnitQuaternion::identity();
    let e = rotation_error(&a, &b0);
    assert!((e - nalgebra::Vector3::new(0.0, 0.0, 0.7)).norm() < 1e-12);
    let flipped = nalgebra::UnitQuaternion::new_unchecked(-a.into_inner());
    assert!((rotation_error(&flipped, &b0) - e).norm() < 1e-12);
    assert!(quat_from_xyzw(&[0.0, 0.0, 0.0, 0.0]).is_err());
    assert!(quat_from_xyzw(&[0.0, 0.0, 0.0, f64::NAN]).is_err());
}

#[test]
fn cartesian_dmp_generalises_to_a_new_orientation_goal() {
    let d = pose_demo(201, 2.0, 1.0);
    let c = CartesianDmp::fit(std::slice::from_ref(&d), &DmpValidParams::default()).expect("fit");
    let g = nalgebra::UnitQuaternion::from_euler_angles(0.9, 0.3, -0.5);
    let gq = spair::primitive::cartesian::quat_to_xyzw(&g);
    let r = c
        .rollout(
            &d.position[0],
            &d.orientation[0],
            &[0.0, 0.0, 0.5],
            &gq,
            3.0,
            0.02,
        )
        .expect("rollout");
    let end = quat_from_xyzw(&r.orientation[r.orientation.len() - 1]).expect("q");
    assert!(
        rotation_error(&g, &end).norm() < 1e-3,
        "{}",
        rotation_error(&g, &end).norm()
    );
    for q in &r.orientation {
        assert!((q.iter().map(|v| v * v).sum::<f64>().sqrt() - 1.0).abs() < 1e-12);
    }
    let p = r.position[r.position.len() - 1];
    assert!((p[2] - 0.5).abs() < 1e-3 && p[0].abs() < 1e-3);
}
