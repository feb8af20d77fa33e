//! ROS1 bags written by spair's own minimal writer: decoding of the five supported
//! message types from their stored definitions, alignment on one clock, truncated
//! bags, unknown message types, and the CLI (`spair bag`, bags in `spair segment`
//! and `spair monitor`).

use spair::signal::bag::export::{export, Cell, Interp, TopicSelection};
use spair::signal::bag::msgdef::{FieldPath, Leaf};
use spair::signal::bag::writer::{self, BagWriter, MsgBuf};
use spair::signal::bag::{Bag, BagError};
use std::path::Path;
use std::process::Command;

const T0: f64 = 1_700_000_000.0;

fn wrench(k: u32, t: f64) -> Vec<u8> {
    let f = k as f64;
    MsgBuf::default()
        .header(k, t, "ft")
        .f64s(&[f, 2.0 * f, -f, 0.1, 0.2, 0.3])
        .0
}

fn joints(k: u32, t: f64, swapped: bool) -> Vec<u8> {
    let (a, b) = (k as f64 * 0.1, -(k as f64) * 0.1);
    let (names, pos) = if swapped {
        (["b", "a"], [b, a])
    } else {
        (["a", "b"], [a, b])
    };
    MsgBuf::default()
        .header(k, t, "")
        .str_array(&names)
        .f64_array(&pos)
        .f64_array(&[0.0, 0.0])
        .f64_array(&[])
        .0
}

fn pose_twist_wrench(k: u32, t: f64) -> Vec<u8> {
    let f = k as f64;
    MsgBuf::default()
        .header(k, t, "base")
        .f64s(&[f, 0.5, 0.25, 0.0, 0.0, 0.0, 1.0])
        .f64s(&[0.1, 0.0, 0.0, 0.0, 0.0, f])
        .f64s(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
        .0
}

/// 100 messages of /ft at 100 Hz, 50 of /joints at 50 Hz, and the other types.
fn sample_bag(per_chunk: usize) -> BagWriter {
    let mut w = BagWriter::new(per_chunk);
    let ft = w.connection(
        "/ft",
        "geometry_msgs/WrenchStamped",
        &writer::wrench_stamped(),
    );
    let js = w.connection("/joints", "sensor_msgs/JointState", &writer::joint_state());
    let ps = w.connection(
        "/pose",
        "geometry_msgs/PoseStamped",
        &writer::pose_stamped(),
    );
    let tw = w.connection(
        "/twist",
        "geometry_msgs/TwistStamped",
        &writer::twist_stamped(),
    );
    let ep = w.connection(
        "/robot/limb/right/endpoint_state",
        "baxter_core_msgs/EndpointState",
        &writer::endpoint_state(),
    );
    for k in 0..100u32 {
        let t = T0 + k as f64 * 0.01;
        w.message(ft, t + 0.001, wrench(k, t));
        if k % 2 == 0 {
            w.message(js, t + 0.002, joints(k / 2, t, k % 4 == 2));
        }
        if k % 10 == 0 {
            let p = MsgBuf::default()
                .header(k, t, "map")
                .f64s(&[1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0])
                .0;
            w.message(ps, t, p);
            let tv = MsgBuf::default()
                .header(k, t, "base")
                .f64s(&[0.5, 0.0, 0.0, 0.0, 0.0, -0.5])
                .0;
            w.message(tw, t, tv);
            w.message(ep, t, pose_twist_wrench(k, t));
        }
    }
    w
}

fn open(bytes: Vec<u8>) -> Bag {
    Bag::from_bytes(Path::new("test.bag"), bytes).unwrap()
}

fn sel(s: &str) -> TopicSelection {
    s.parse().unwrap()
}

fn num(c: &Cell) -> f64 {
    match c {
        Cell::Num(v) => *v,
        Cell::Text(t) => panic!("text cell {t}"),
    }
}

#[test]
fn info_counts_types_and_rates() {
    let bag = open(sample_bag(16).to_bytes());
    assert!(bag.problems.is_empty(), "{:?}", bag.problems);
    let info = bag.info();
    let ft = info.iter().find(|t| t.topic == "/ft").unwrap();
    assert_eq!(ft.count, 100);
    assert_eq!(ft.msg_type, "geometry_msgs/WrenchStamped");
    assert!((ft.rate_hz - 100.0).abs() < 0.5, "{}", ft.rate_hz);
    let js = info.iter().find(|t| t.topic == "/joints").unwrap();
    assert_eq!(js.count, 50);
    assert!(info.iter().all(|t| t.undecodable.is_none()));
    assert_eq!(info.len(), 5);
}

#[test]
fn every_supported_type_decodes_from_its_definition() {
    let bag = open(sample_bag(7).to_bytes());
    let ep = bag
        .decode_topic("/robot/limb/right/endpoint_state")
        .unwrap();
    let get = |leaves: &[(FieldPath, Leaf)], p: &str| {
        leaves
            .iter()
            .find(|(k, _)| &**k == p)
            .map(|(_, l)| l.clone())
            .unwrap()
    };
    assert_eq!(get(&ep[3].1, "pose.position.x"), Leaf::Num(30.0));
    assert_eq!(get(&ep[3].1, "twist.angular.z"), Leaf::Num(30.0));
    assert_eq!(get(&ep[3].1, "wrench.torque.z"), Leaf::Num(6.0));
    assert_eq!(get(&ep[3].1, "header.frame_id"), Leaf::Text("base".into()));
    let pose = bag.decode_topic("/pose").unwrap();
    assert_eq!(get(&pose[0].1, "pose.orientation.w"), Leaf::Num(1.0));
    let tw = bag.decode_topic("/twist").unwrap();
    assert_eq!(get(&tw[0].1, "twist.angular.z"), Leaf::Num(-0.5));
    // Stamps come from header.stamp (the record times are 1-2 ms later).
    let ft = bag.decode_topic("/ft").unwrap();
    assert!((ft[5].0 - (T0 + 0.05)).abs() < 1e-6);
    // JointState: by index and by joint name, whatever the order in the message.
    let js = bag.decode_topic("/joints").unwrap();
    for (k, (_, leaves)) in js.iter().enumerate() {
        assert_eq!(get(leaves, "position.a"), Leaf::Num(k as f64 * 0.1));
        assert_eq!(get(leaves, "position.b"), Leaf::Num(-(k as f64) * 0.1));
    }
}

#[test]
fn export_aligns_topics_linearly_or_nearest() {
    let bag = open(sample_bag(32).to_bytes());
    let topics = [
        sel("/ft:wrench.force.x=fx,wrench.force.y=fy"),
        sel("/joints:position.a=qa"),
    ];
    let lin = export(&bag, &topics, None, Interp::Linear).unwrap();
    assert_eq!(lin.columns, ["fx", "fy", "qa"]);
    // The overlap runs from the first to the last joint state: t = 0 .. 0.98 s.
    assert_eq!(lin.time.len(), 99);
    assert!((lin.t0 - T0).abs() < 1e-6);
    // /ft message 1 (fx = 1) lies between joint states 0 (qa = 0) and 1 (qa = 0.1).
    assert!((num(&lin.rows[1][0]) - 1.0).abs() < 1e-9);
    assert!(
        (num(&lin.rows[1][2]) - 0.05).abs() < 1e-6,
        "{:?}",
        lin.rows[1]
    );
    let near = export(&bag, &topics, Some(100.0), Interp::Nearest).unwrap();
    let q = num(&near.rows[1][2]);
    assert!(q == 0.0 || (q - 0.1).abs() < 1e-12, "{q}");
    // The CSV is what the strict reader reads.
    let csv = lin.to_csv().unwrap();
    let rec =
        spair::signal::read_csv_from(Path::new("x.csv"), &csv[..], &Default::default()).unwrap();
    assert_eq!(rec.series.columns, ["fx", "fy", "qa"]);
    assert_eq!(rec.series.len(), 99);
}

#[test]
fn export_refuses_unknown_topics_fields_and_duplicates() {
    let bag = open(sample_bag(32).to_bytes());
    let e = export(&bag, &[sel("/nope")], None, Interp::Linear)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("test.bag") && e.contains("no topic `/nope`") && e.contains("/ft"),
        "{e}"
    );
    let e = export(&bag, &[sel("/ft:wrench.force.w")], None, Interp::Linear)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no field `wrench.force.w`") && e.contains("wrench.force.x"),
        "{e}"
    );
    let e = export(
        &bag,
        &[sel("/ft:wrench.force.x=a"), sel("/pose:pose.position.x=a")],
        None,
        Interp::Linear,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("column `a` is asked for twice"), "{e}");
}

#[test]
fn truncated_bag_keeps_what_was_readable() {
    let full = sample_bag(10).to_bytes();
    // Cut in the middle of the file: the index section and later chunks are lost.
    let cut = full.len() / 2;
    let bag = open(full[..cut].to_vec());
    assert!(!bag.problems.is_empty());
    let all = bag.problems.join("\n");
    assert!(
        all.contains("index_pos") && all.contains("truncated"),
        "{all}"
    );
    assert!(all.contains("offset"), "{all}");
    let ft = bag.info().into_iter().find(|t| t.topic == "/ft").unwrap();
    assert!(ft.count > 10 && ft.count < 100, "{}", ft.count);
    // What was read still exports.
    let t = export(&bag, &[sel("/ft:wrench.force.x")], None, Interp::Linear).unwrap();
    assert_eq!(t.time.len(), ft.count);
    // Cut inside the bag header: a clear error naming the offset.
    let e = Bag::from_bytes(Path::new("cut.bag"), full[..100].to_vec()).unwrap_err();
    assert!(matches!(e, BagError::Format { offset: 13, .. }), "{e}");
    assert!(e.to_string().starts_with("cut.bag: offset 13:"), "{e}");
}

#[test]
fn unknown_message_type_is_a_clear_error() {
    let mut w = sample_bag(50);
    let c = w.connection("/mystery", "acme_msgs/Thing", "");
    let c2 = w.connection("/broken", "acme_msgs/Other", "Widget w\n");
    w.message(c, T0 + 0.5, vec![1, 2, 3]);
    w.message(c2, T0 + 0.5, vec![1, 2, 3]);
    let bag = open(w.to_bytes());
    let info = bag.info();
    let m = info.iter().find(|t| t.topic == "/mystery").unwrap();
    assert_eq!(m.count, 1);
    assert!(m.undecodable.is_some());
    let e = bag.decode_topic("/mystery").unwrap_err().to_string();
    assert!(e.starts_with("test.bag: topic `/mystery` (acme_msgs/Thing): definition in the connection record at offset "), "{e}");
    assert!(e.contains("unknown message type"), "{e}");
    let e = bag.decode_topic("/broken").unwrap_err().to_string();
    assert!(
        e.contains("acme_msgs/Widget") && e.contains("not defined"),
        "{e}"
    );
    // The other topics are unaffected.
    assert_eq!(bag.decode_topic("/ft").unwrap().len(), 100);
}

#[test]
fn corrupt_message_bytes_name_the_record() {
    let mut w = BagWriter::new(4);
    let ft = w.connection(
        "/ft",
        "geometry_msgs/WrenchStamped",
        &writer::wrench_stamped(),
    );
    for k in 0..6 {
        let mut m = wrench(k, T0 + k as f64);
        if k == 5 {
            m.truncate(20);
        }
        w.message(ft, T0 + k as f64, m);
    }
    let bag = open(w.to_bytes());
    let e = bag.decode_topic("/ft").unwrap_err().to_string();
    assert!(e.contains("message record 1 of the chunk at offset"), "{e}");
    assert!(e.contains("offset 18: message ends"), "{e}");
}

fn spair() -> Command {
    Command::new(env!("CARGO_BIN_EXE_spair"))
}

#[test]
fn cli_info_export_and_bags_in_segment_and_monitor() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("run.bag");
    std::fs::write(&bag, sample_bag(25).to_bytes()).unwrap();
    let out = spair().args(["bag", "info"]).arg(&bag).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{text}");
    assert!(
        text.contains("/ft")
            && text.contains("geometry_msgs/WrenchStamped")
            && text.contains("100"),
        "{text}"
    );

    let csv = dir.path().join("run.csv");
    let out = spair()
        .args(["bag", "export"])
        .arg(&bag)
        .args([
            "--topic",
            "/ft:wrench.force.x=fx,wrench.force.y=fy",
            "--topic",
            "/joints:position.a=qa",
        ])
        .args(["--rate", "50", "--out"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("time,fx,fy,qa\n"), "{text}");
    assert_eq!(text.lines().count(), 1 + 50);

    // A bag straight into `spair segment` and `spair monitor train`.
    let out = spair()
        .arg("segment")
        .arg(&bag)
        .args([
            "--topic",
            "/ft:wrench.force.x=fx,wrench.force.y=fy",
            "--columns",
            "fx,fy",
        ])
        .args(["--iterations", "5", "--burn-in", "1", "--quiet", "--out"])
        .arg(dir.path().join("seg"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = spair()
        .args(["monitor", "train"])
        .arg(&bag)
        .arg(&bag)
        .arg(&bag)
        .args([
            "--topic",
            "/ft:wrench.force.x=fx",
            "--columns",
            "fx",
            "--iterations",
            "5",
            "--out",
        ])
        .arg(dir.path().join("m.json"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // A bag without --topic is refused with a hint.
    let out = spair()
        .args(["monitor", "train"])
        .arg(&bag)
        .args(["--columns", "fx", "--out", "x.json"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && err.contains("needs --topic"),
        "{err}"
    );
}
