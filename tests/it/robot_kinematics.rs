//! Robot models and kinematics: the project's Baxter against the manufacturer's
//! description, the Jacobian against finite differences, IK round trips, broken
//! URDFs, the SCITOS base, and the `spair robot` commands.

use nalgebra::{Isometry3, Vector3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::robot::{Chain, IkParams, IkTarget, JointKind, RobotError, RobotModel};
use std::collections::HashMap;
use std::path::PathBuf;

fn crate_file(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn baxter() -> RobotModel {
    RobotModel::load(crate_file("robots/baxter.urdf")).expect("robots/baxter.urdf loads")
}

/// The manufacturer's Baxter description as fixtures (`tests/fixtures/`): its
/// `spair robot info --json` output, and the pose of each of its links at the
/// configurations of `baxter_reference_configs.txt`. Where they came from and how
/// to regenerate them: `tests/fixtures/baxter_reference.sh`.
struct Reference {
    info: serde_json::Value,
    configs: Vec<HashMap<String, f64>>,
    /// (configuration, link, pose)
    poses: Vec<(usize, String, Isometry3<f64>)>,
}

fn fixture(name: &str) -> String {
    let path = crate_file("tests/fixtures").join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn data_lines(text: &str) -> impl Iterator<Item = &str> {
    text.lines()
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
}

fn parse_pose(json: &str) -> Isometry3<f64> {
    let v: serde_json::Value = serde_json::from_str(json).unwrap();
    let num = |key: &str, i: usize| v[key][i].as_f64().unwrap();
    spair::robot::pose_from_xyz_xyzw(
        [num("position", 0), num("position", 1), num("position", 2)],
        std::array::from_fn(|i| num("orientation_xyzw", i)),
    )
    .unwrap()
}

fn reference() -> Reference {
    let info = serde_json::from_str(&fixture("baxter_reference_info.json")).unwrap();
    let configs = data_lines(&fixture("baxter_reference_configs.txt"))
        .map(|l| {
            l.split(',')
                .map(|kv| {
                    let (k, v) = kv.split_once('=').unwrap();
                    (k.to_string(), v.parse().unwrap())
                })
                .collect()
        })
        .collect();
    let poses = data_lines(&fixture("baxter_reference_fk.tsv"))
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            (f[0].parse().unwrap(), f[1].to_string(), parse_pose(f[2]))
        })
        .collect();
    Reference {
        info,
        configs,
        poses,
    }
}

impl Reference {
    fn links(&self) -> Vec<String> {
        let links = self.info["links"].as_array().unwrap();
        links
            .iter()
            .map(|l| l["name"].as_str().unwrap().to_string())
            .collect()
    }

    fn joint(&self, name: &str) -> &serde_json::Value {
        let joints = self.info["joints"].as_array().unwrap();
        joints.iter().find(|j| j["name"] == name).unwrap()
    }

    /// Moving joints from the root to `link`, root first.
    fn moving_joints_to(&self, link: &str) -> Vec<String> {
        let links = self.info["links"].as_array().unwrap();
        let mut out = Vec::new();
        let mut at = link.to_string();
        while let Some(j) = links
            .iter()
            .find(|l| l["name"] == at.as_str())
            .and_then(|l| l["parent_joint"].as_str())
        {
            let joint = self.joint(j);
            if joint["type"] != "fixed" {
                out.push(j.to_string());
            }
            at = joint["parent"].as_str().unwrap().to_string();
        }
        out.reverse();
        out
    }
}

fn random_named(model: &RobotModel, rng: &mut StdRng) -> HashMap<String, f64> {
    model
        .moving_joints()
        .map(|j| {
            let (lo, hi) = if j.limits.lower.is_finite() && j.limits.upper.is_finite() {
                (j.limits.lower, j.limits.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            (j.name.clone(), rng.random_range(lo..=hi))
        })
        .collect()
}

fn values(chain: &Chain, named: &HashMap<String, f64>) -> Vec<f64> {
    chain.joint_names().iter().map(|n| named[*n]).collect()
}

fn pose_gap(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    (
        (a.translation.vector - b.translation.vector).norm(),
        a.rotation.angle_to(&b.rotation),
    )
}

#[test]
fn baxter_fk_matches_the_manufacturer_description() {
    let ours = baxter();
    let theirs = reference();
    // Every link the two files share, except the tool frames, which this project
    // puts between the gripper pads.
    let links: Vec<String> = theirs
        .links()
        .into_iter()
        .filter(|n| ours.link_index(n).is_ok() && !n.ends_with("_gripper"))
        .collect();
    for must in [
        "right_hand",
        "left_hand",
        "right_wrist",
        "head",
        "right_gripper_base",
    ] {
        assert!(links.iter().any(|l| l == must), "{must} not compared");
    }
    for l in &links {
        let chain = ours.chain("base", l).unwrap();
        assert_eq!(
            chain.joint_names(),
            theirs.moving_joints_to(l),
            "moving joints to {l}"
        );
    }
    let mut compared = 0;
    let mut worst = (0.0f64, 0.0f64);
    for (config, link, expected) in &theirs.poses {
        if !links.contains(link) {
            continue;
        }
        let chain = ours.chain("base", link).unwrap();
        let pose = chain
            .pose(&values(&chain, &theirs.configs[*config]))
            .unwrap();
        let (dp, dr) = pose_gap(&pose, expected);
        worst = (worst.0.max(dp), worst.1.max(dr));
        assert!(
            dp <= 1e-6 && dr <= 1e-6,
            "configuration {config}, {link}: {dp} m, {dr} rad"
        );
        compared += 1;
    }
    assert_eq!(compared, links.len() * theirs.configs.len());
    assert!(worst.0 < 1e-9, "worst position gap {worst:?}");
    // At zero the right hand sits where pinocchio and rapier put it.
    let hand = ours
        .chain("base", "right_hand")
        .unwrap()
        .pose(&[0.0; 7])
        .unwrap();
    let expect = Vector3::new(0.797462, -0.992465, 0.320976);
    assert!((hand.translation.vector - expect).norm() < 1e-6);
}

#[test]
fn baxter_joints_and_limits_match_the_manufacturer_description() {
    let ours = baxter();
    let theirs = reference();
    for side in ["left", "right"] {
        for j in ["s0", "s1", "e0", "e1", "w0", "w1", "w2"] {
            let name = format!("{side}_{j}");
            let a = ours
                .joint(&name)
                .unwrap_or_else(|| panic!("{name} missing"));
            let b = theirs.joint(&name);
            assert_eq!(a.kind, JointKind::Revolute);
            assert_eq!(b["type"], "revolute", "{name}");
            let num = |key: &str| b[key].as_f64().unwrap();
            let limits = (
                a.limits.lower,
                a.limits.upper,
                a.limits.velocity,
                a.limits.effort,
            );
            let expected = (num("lower"), num("upper"), num("velocity"), num("effort"));
            assert_eq!(limits, expected, "{name}");
            let axis: Vec<f64> = (0..3).map(|i| b["axis"][i].as_f64().unwrap()).collect();
            assert_eq!(a.axis.as_slice(), &axis[..], "{name}");
        }
    }
    for l in [
        "right_gripper_l_finger_tip_pad",
        "right_gripper_r_finger_tip_pad",
        "left_gripper_l_finger_tip_pad",
        "left_gripper_base",
        "right_gripper",
    ] {
        ours.link_index(l).unwrap();
    }
    let f = ours.joint("right_gripper_l_finger_joint").unwrap();
    assert_eq!(f.kind, JointKind::Prismatic);
    let r = ours.joint("right_gripper_r_finger_joint").unwrap();
    assert_eq!(
        r.mimic.as_ref().map(|m| (m.joint.as_str(), m.multiplier)),
        Some(("right_gripper_l_finger_joint", -1.0))
    );
    // No meshes: primitive collision shapes only.
    for l in &ours.urdf().links {
        for c in &l.collision {
            assert!(
                !matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }),
                "{} has a mesh",
                l.name
            );
        }
        // `base` is a massless frame, as in the manufacturer's file (KDL and
        // Gazebo expect a root link without inertia).
        assert!(
            l.name == "base" || l.inertial.mass.value > 0.0,
            "{} has no mass",
            l.name
        );
    }
    // Both pads touch at y = 0 when the gripper is closed, and the tool frame lies between them.
    let pad = |n: &str| {
        ours.chain("right_gripper_base", n)
            .unwrap()
            .pose(&[0.0])
            .unwrap()
    };
    let (l, r) = (
        pad("right_gripper_l_finger_tip_pad"),
        pad("right_gripper_r_finger_tip_pad"),
    );
    let tool = ours
        .chain("right_gripper_base", "right_gripper")
        .unwrap()
        .pose(&[])
        .unwrap();
    assert!((l.translation.vector - r.translation.vector).norm() < 1e-12);
    assert!((l.translation.vector - tool.translation.vector).norm() < 1e-12);
    let open = ours
        .chain("right_gripper_base", "right_gripper_l_finger_tip_pad")
        .unwrap()
        .pose(&[0.02])
        .unwrap();
    assert!((open.translation.y - 0.02).abs() < 1e-12);
}

/// Central differences of FK, columns `[dp/dq; ω]` with `ω` from the relative rotation.
fn numeric_jacobian(chain: &Chain, q: &[f64]) -> nalgebra::Matrix6xX<f64> {
    let h = 1e-6;
    let mut jac = nalgebra::Matrix6xX::zeros(chain.dof());
    for i in 0..chain.dof() {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[i] += h;
        qm[i] -= h;
        let (tp, tm) = (chain.pose(&qp).unwrap(), chain.pose(&qm).unwrap());
        let v = (tp.translation.vector - tm.translation.vector) / (2.0 * h);
        let w = (tp.rotation * tm.rotation.inverse()).scaled_axis() / (2.0 * h);
        jac.column_mut(i).fixed_rows_mut::<3>(0).copy_from(&v);
        jac.column_mut(i).fixed_rows_mut::<3>(3).copy_from(&w);
    }
    jac
}

#[test]
fn jacobian_equals_finite_differences() {
    let m = baxter();
    let mut rng = StdRng::seed_from_u64(11);
    // Down the tree, across the tree (up from one hand, down to the other), and
    // through a prismatic finger.
    for (from, to) in [
        ("base", "right_hand"),
        ("right_hand", "left_hand"),
        ("base", "right_gripper_l_finger_tip_pad"),
        ("right_gripper_r_finger_tip_pad", "torso"),
    ] {
        let chain = m.chain(from, to).unwrap();
        for _ in 0..20 {
            let q = chain.random_joints(&mut rng);
            let analytic = chain.jacobian(&q).unwrap();
            let numeric = numeric_jacobian(&chain, &q);
            let err = (&analytic - &numeric).amax();
            assert!(err < 1e-6, "{from} → {to}: max |J - J_fd| = {err}");
        }
    }
}

#[test]
fn chains_going_up_the_tree_compose() {
    let m = baxter();
    let mut rng = StdRng::seed_from_u64(3);
    let named = random_named(&m, &mut rng);
    let pose = |a: &str, b: &str| {
        let c = m.chain(a, b).unwrap();
        c.pose(&values(&c, &named)).unwrap()
    };
    let direct = pose("right_gripper", "left_hand_camera");
    let via_base = pose("base", "right_gripper").inverse() * pose("base", "left_hand_camera");
    let (dp, dr) = pose_gap(&direct, &via_base);
    assert!(dp < 1e-12 && dr < 1e-9, "{dp} {dr}");
    let back = pose("left_hand_camera", "right_gripper");
    let (dp, dr) = pose_gap(&back, &direct.inverse());
    assert!(dp < 1e-12 && dr < 1e-9);
    assert_eq!(m.chain("right_hand", "right_hand").unwrap().dof(), 0);
    assert_eq!(m.chain("right_hand", "left_hand").unwrap().dof(), 14);
}

#[test]
fn ik_round_trips_on_random_reachable_poses() {
    let m = baxter();
    let params = IkParams {
        max_attempts: 50,
        ..IkParams::default()
    };
    for (to, seed) in [("right_hand", 1u64), ("left_gripper", 2)] {
        let chain = m.chain("base", to).unwrap();
        let mut rng = StdRng::seed_from_u64(seed);
        let n = 50;
        let mut solved = 0;
        for _ in 0..n {
            let target = chain.pose(&chain.random_joints(&mut rng)).unwrap();
            let start = chain.random_joints(&mut rng);
            let sol = chain
                .solve_ik_with_rng(&IkTarget::Pose(target), Some(&start), &params, &mut rng)
                .unwrap();
            assert!(
                chain.within_limits(&sol.joints, 0.0),
                "solution outside the limits"
            );
            if sol.converged {
                solved += 1;
                let (dp, dr) = pose_gap(&chain.pose(&sol.joints).unwrap(), &target);
                assert!(dp <= 1e-5 && dr <= 1e-4, "converged but {dp} m, {dr} rad");
                assert!((dp - sol.position_error).abs() < 1e-12);
            }
        }
        let rate = solved as f64 / n as f64;
        assert!(rate >= 0.95, "{to}: solve rate {rate}");
    }
}

#[test]
fn ik_position_only_and_edge_cases() {
    let m = baxter();
    let chain = m.chain("base", "right_hand").unwrap();
    let mut rng = StdRng::seed_from_u64(5);
    let params = IkParams::default();
    let mut solved = 0;
    for _ in 0..30 {
        let p = chain
            .pose(&chain.random_joints(&mut rng))
            .unwrap()
            .translation
            .vector;
        let sol = chain
            .solve_ik(&IkTarget::Position(p), None, &params)
            .unwrap();
        assert_eq!(sol.orientation_error, None);
        if sol.converged {
            solved += 1;
            let got = chain.pose(&sol.joints).unwrap().translation.vector;
            assert!((got - p).norm() <= 1e-5);
        }
    }
    assert!(solved >= 29, "position-only solved {solved}/30");
    // Starting at the answer: converged at once.
    let q = chain.random_joints(&mut rng);
    let sol = chain
        .solve_ik(&IkTarget::Pose(chain.pose(&q).unwrap()), Some(&q), &params)
        .unwrap();
    assert!(sol.converged && sol.attempts == 1 && sol.iterations == 0);
    // Out of reach: not converged, but a configuration within limits.
    let far = IkTarget::Position(Vector3::new(5.0, 0.0, 0.0));
    let sol = chain
        .solve_ik(
            &far,
            None,
            &IkParams {
                max_attempts: 3,
                ..params.clone()
            },
        )
        .unwrap();
    assert!(!sol.converged && chain.within_limits(&sol.joints, 0.0));
    // Reproducible without a time budget.
    let t = IkTarget::Pose(chain.pose(&chain.random_joints(&mut rng)).unwrap());
    assert_eq!(
        chain.solve_ik(&t, None, &params).unwrap(),
        chain.solve_ik(&t, None, &params).unwrap()
    );
    // Bad inputs.
    assert!(matches!(
        chain.pose(&[0.0; 6]),
        Err(RobotError::JointCount {
            expected: 7,
            found: 6,
            ..
        })
    ));
    assert!(chain.pose(&[f64::NAN; 7]).is_err());
    assert!(chain
        .solve_ik(
            &t,
            None,
            &IkParams {
                position_tolerance: 0.0,
                ..params.clone()
            }
        )
        .is_err());
    assert!(chain
        .solve_ik(
            &IkTarget::Position(Vector3::new(f64::NAN, 0.0, 0.0)),
            None,
            &params
        )
        .is_err());
    assert!(matches!(
        m.chain("base", "right_hnd"),
        Err(RobotError::UnknownLink { .. })
    ));
}

const GOOD: &str = r#"<robot name="t">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="ab" type="revolute">
    <parent link="a"/><child link="b"/><origin xyz="0 0 0.1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="bc" type="prismatic">
    <parent link="b"/><child link="c"/><axis xyz="1 0 0"/>
    <limit lower="0" upper="0.2" effort="1" velocity="1"/>
  </joint>
</robot>"#;

fn load_err(text: &str) -> String {
    match RobotModel::from_urdf_str(text, "broken.urdf") {
        Ok(_) => panic!("loaded a broken URDF:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn broken_urdfs_give_errors_naming_the_element() {
    let m = RobotModel::from_urdf_str(GOOD, "good.urdf").unwrap();
    assert_eq!(m.chain("a", "c").unwrap().dof(), 2);

    let e = load_err(&GOOD.replace(r#"<child link="c"/>"#, r#"<child link="d"/>"#));
    assert!(
        e.contains("broken.urdf") && e.contains("joint `bc`") && e.contains("child link `d`"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"<parent link="a"/>"#, r#"<parent link="c"/>"#));
    assert!(
        e.contains("cycle") && e.contains("`ab`") && e.contains("`bc`"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"xyz="0 0 0.1""#, r#"xyz="0 0 0.1m""#));
    assert!(
        e.contains("joint `ab`") && e.contains("0.1m") && e.contains("line 6"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"upper="0.2""#, r#"upper="nan""#));
    assert!(e.contains("joint `bc`") && e.contains("not finite"), "{e}");

    let e = load_err(&GOOD.replace(r#"type="prismatic""#, r#"type="hinge""#));
    assert!(
        e.contains("joint `bc`") && e.contains("unknown joint type `hinge`"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"<link name="c"/>"#, r#"<link name="c"/><link name="z"/>"#));
    assert!(
        e.contains("root") && e.contains("`a`") && e.contains("`z`"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"<link name="b"/>"#, r#"<link name="b"/><link name="b"/>"#));
    assert!(e.contains("link `b`") && e.contains("twice"), "{e}");

    let e = load_err(&GOOD.replace(
        r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        "",
    ));
    assert!(e.contains("joint `ab`") && e.contains("<limit"), "{e}");

    let e = load_err(&GOOD.replace(r#"lower="-1" upper="1""#, r#"lower="1" upper="-1""#));
    assert!(
        e.contains("joint `ab`") && e.contains("lower is above upper"),
        "{e}"
    );

    let e = load_err(&GOOD.replace(r#"<axis xyz="0 0 1"/>"#, r#"<axis xyz="0 0 0"/>"#));
    assert!(e.contains("joint `ab`") && e.contains("zero"), "{e}");

    let e = load_err(&GOOD.replace(r#"<link name="c"/>"#, r#"<link name="c"><inertial><mass value="-2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#));
    assert!(e.contains("link `c`") && e.contains("mass"), "{e}");

    // Floating joints load, but cannot be part of a chain.
    let m = RobotModel::from_urdf_str(
        &GOOD.replace(r#"type="prismatic""#, r#"type="floating""#),
        "f.urdf",
    )
    .unwrap();
    let e = m.chain("a", "c").unwrap_err().to_string();
    assert!(e.contains("joint `bc`") && e.contains("floating"), "{e}");

    // urdf-rs errors (here: malformed XML) carry the file path.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.urdf");
    std::fs::write(&path, GOOD.replace("</robot>", "")).unwrap();
    let e = RobotModel::load(&path).unwrap_err();
    assert!(matches!(e, RobotError::Urdf { .. }), "{e}");
    assert!(e.to_string().contains("bad.urdf"), "{e}");
    let e = RobotModel::load(dir.path().join("absent.urdf"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("absent.urdf"), "{e}");
}

#[test]
fn scitos_loads_with_its_drive() {
    let m = RobotModel::load(crate_file("robots/scitos.urdf")).unwrap();
    assert_eq!(m.root().name, "base_footprint");
    for w in ["left_wheel_joint", "right_wheel_joint"] {
        let j = m.joint(w).unwrap_or_else(|| panic!("{w} missing"));
        assert_eq!(j.kind, JointKind::Continuous);
        assert!((j.limits.velocity - 1.0 / 0.095).abs() < 0.01);
        assert_eq!(j.axis.into_inner(), Vector3::y());
    }
    assert_eq!(
        m.joint("caster_swivel_joint").unwrap().kind,
        JointKind::Continuous
    );
    let laser = m.chain("base_footprint", "base_laser_link").unwrap();
    assert_eq!(laser.dof(), 0);
    let z = laser.pose(&[]).unwrap().translation.z;
    assert!(z > 0.1 && z < 0.4, "laser height {z}");
    // Wheels touch the floor.
    let wheel = m
        .chain("base_footprint", "left_wheel")
        .unwrap()
        .pose(&[0.3])
        .unwrap();
    assert!((wheel.translation.z - 0.095).abs() < 1e-12);
    assert_eq!(
        m.chain("base_footprint", "head_xtion_rgb_optical_frame")
            .unwrap()
            .joint_names(),
        ["pan", "tilt"]
    );
}

fn spair(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_spair"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

#[test]
fn robot_commands() {
    let out = spair(&[
        "robot",
        "fk",
        "robots/baxter.urdf",
        "--from",
        "base",
        "--to",
        "right_hand",
        "--joints",
        "right_s0=0.1,right_s1=-0.5",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = baxter();
    let chain = m.chain("base", "right_hand").unwrap();
    let pose = chain.pose(&[0.1, -0.5, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let p: Vec<f64> = serde_json::from_value(v["position"].clone()).unwrap();
    let q: Vec<f64> = serde_json::from_value(v["orientation_xyzw"].clone()).unwrap();
    assert!((Vector3::new(p[0], p[1], p[2]) - pose.translation.vector).norm() < 1e-12);
    assert_eq!(q.len(), 4);

    let out = spair(&[
        "robot",
        "fk",
        "robots/baxter.urdf",
        "--from",
        "base",
        "--to",
        "right_hand",
        "--joints",
        "right_s9=0.1",
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("right_s9"));

    let target = format!(
        "{},{},{},{},{},{},{}",
        p[0], p[1], p[2], q[0], q[1], q[2], q[3]
    );
    let out = spair(&[
        "robot",
        "ik",
        "robots/baxter.urdf",
        "--from",
        "base",
        "--to",
        "right_hand",
        "--target",
        &target,
        "--seed",
        "3",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["converged"], true);
    assert!(v["position_error"].as_f64().unwrap() <= 1e-5);
    assert!(v["joints"]["right_w2"].is_number());

    let out = spair(&[
        "robot",
        "ik-eval",
        "robots/baxter.urdf",
        "--from",
        "base",
        "--to",
        "right_hand",
        "--poses",
        "20",
        "--seed",
        "1",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["solve_rate"].as_f64().unwrap() >= 0.9);
    for k in ["mean_ms", "median_ms", "p99_ms"] {
        assert!(v[k].as_f64().unwrap() > 0.0, "{k}");
    }

    let out = spair(&["robot", "info", "robots/scitos.urdf", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["root"], "base_footprint");
    let out = spair(&["robot", "info", "robots/baxter.urdf"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("right_gripper_l_finger_joint"));
}
