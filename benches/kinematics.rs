//! FK, Jacobian and IK on the Baxter right arm (`base` → `right_hand`, 7 joints):
//! spair's kinematics against OpenRR's `k` 0.32 (a dev-dependency used only here;
//! it is on nalgebra 0.30, so its values are converted through plain arrays).
//!
//! Anchors from the literature: Pinocchio FK 0.86 µs and Jacobian 1.0 µs (UR5);
//! TRAC-IK solves 99.4 % of 10,000 random Baxter poses in 0.56 ms mean (KDL 60.7 %,
//! 0.44 ms). Before timing, the bench prints both libraries' IK solve rates on the
//! same random reachable poses and checks that their FK agree.

use criterion::{criterion_group, criterion_main, Criterion};
use rand::rngs::StdRng;
use rand::SeedableRng;
use spair::robot::{Chain, IkParams, IkTarget, RobotModel};
use std::hint::black_box;
use std::time::Instant;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/robots/baxter.urdf");

struct Setup {
    chain: Chain,
    arm: k::SerialChain<f64>,
    configs: Vec<Vec<f64>>,
    targets: Vec<(nalgebra::Isometry3<f64>, Vec<f64>)>,
}

fn to_k(p: &nalgebra::Isometry3<f64>) -> k::Isometry3<f64> {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    k::Isometry3::from_parts(
        k::Translation3::new(t.x, t.y, t.z),
        k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q.w, q.i, q.j, q.k)),
    )
}

fn setup() -> Setup {
    let model = RobotModel::load(URDF).expect("robots/baxter.urdf");
    let chain = model.chain("base", "right_hand").expect("chain");
    let tree = k::Chain::<f64>::from_urdf_file(URDF).expect("k loads the URDF");
    let end = tree.find_link("right_hand").expect("k finds right_hand");
    let arm = k::SerialChain::from_end(end);
    assert_eq!(arm.dof(), chain.dof());
    let mut rng = StdRng::seed_from_u64(42);
    let configs: Vec<Vec<f64>> = (0..256).map(|_| chain.random_joints(&mut rng)).collect();
    for q in &configs {
        arm.set_joint_positions_unchecked(q);
        let a = arm.end_transform();
        let b = chain.pose(q).expect("fk");
        let d = (a.translation.vector
            - k::Vector3::new(b.translation.x, b.translation.y, b.translation.z))
        .norm();
        assert!(d < 1e-9, "k and spair FK differ by {d} m");
    }
    let targets = (0..1000)
        .map(|_| {
            let t = chain.pose(&chain.random_joints(&mut rng)).expect("fk");
            (t, chain.random_joints(&mut rng))
        })
        .collect();
    Setup {
        chain,
        arm,
        configs,
        targets,
    }
}

fn solve_rates(s: &Setup) {
    let params = IkParams::default();
    let mut rng = StdRng::seed_from_u64(1);
    let t0 = Instant::now();
    let ok = s
        .targets
        .iter()
        .filter(|(t, seed)| {
            s.chain
                .solve_ik_with_rng(&IkTarget::Pose(*t), Some(seed), &params, &mut rng)
                .is_ok_and(|sol| sol.converged)
        })
        .count();
    let spair_ms = t0.elapsed().as_secs_f64() * 1e3 / s.targets.len() as f64;
    use k::InverseKinematicsSolver;
    let solver = k::JacobianIkSolver::new(1e-5, 1e-5, 0.5, 100);
    let t0 = Instant::now();
    let k_ok = s
        .targets
        .iter()
        .filter(|(t, seed)| {
            s.arm.set_joint_positions_clamped(seed);
            solver.solve(&s.arm, &to_k(t)).is_ok()
        })
        .count();
    let k_ms = t0.elapsed().as_secs_f64() * 1e3 / s.targets.len() as f64;
    eprintln!(
        "IK on {} random reachable Baxter right-arm poses (tolerance 1e-5 m / 1e-5 rad):\n  \
         spair (DLS/LM, limits, restarts): solve rate {:.3}, mean {spair_ms:.3} ms\n  \
         k (JacobianIkSolver, single start, 100 iterations): solve rate {:.3}, mean {k_ms:.3} ms",
        s.targets.len(),
        ok as f64 / s.targets.len() as f64,
        k_ok as f64 / s.targets.len() as f64,
    );
}

fn bench(c: &mut Criterion) {
    let s = setup();
    solve_rates(&s);
    let n = s.configs.len();
    let mut g = c.benchmark_group("baxter_right_arm");

    let mut i = 0;
    g.bench_function("spair_fk", |b| {
        b.iter(|| {
            i = (i + 1) % n;
            black_box(s.chain.pose_unchecked(black_box(&s.configs[i])))
        })
    });
    let mut jac = nalgebra::Matrix6xX::zeros(s.chain.dof());
    g.bench_function("spair_jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % n;
            s.chain.jacobian_into(black_box(&s.configs[i]), &mut jac);
            black_box(jac[(0, 0)])
        })
    });
    let params = IkParams::default();
    let mut rng = StdRng::seed_from_u64(2);
    let m = s.targets.len();
    g.bench_function("spair_ik", |b| {
        b.iter(|| {
            i = (i + 1) % m;
            let (t, seed) = &s.targets[i];
            black_box(
                s.chain
                    .solve_ik_with_rng(&IkTarget::Pose(*t), Some(seed), &params, &mut rng),
            )
        })
    });

    g.bench_function("k_fk", |b| {
        b.iter(|| {
            i = (i + 1) % n;
            s.arm
                .set_joint_positions_unchecked(black_box(&s.configs[i]));
            black_box(s.arm.end_transform())
        })
    });
    g.bench_function("k_jacobian", |b| {
        b.iter(|| {
            i = (i + 1) % n;
            s.arm
                .set_joint_positions_unchecked(black_box(&s.configs[i]));
            black_box(k::jacobian(&s.arm))
        })
    });
    use k::InverseKinematicsSolver;
    let solver = k::JacobianIkSolver::new(1e-5, 1e-5, 0.5, 100);
    let targets_k: Vec<_> = s.targets.iter().map(|(t, _)| to_k(t)).collect();
    g.bench_function("k_ik", |b| {
        b.iter(|| {
            i = (i + 1) % m;
            s.arm.set_joint_positions_clamped(&s.targets[i].1);
            black_box(solver.solve(&s.arm, &targets_k[i]).is_ok())
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
