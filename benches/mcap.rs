//! Reading speed of ROS 2 recordings: 100 000 `geometry_msgs/msg/WrenchStamped`
//! messages (100 Hz, 1000 s) in an MCAP file, read (container, chunks) and every
//! message decoded from the stored `ros2msg` schema out of CDR — uncompressed
//! and zstd chunks — against the ROS 1 bag reader on the same messages (in-run
//! baseline). Target: ≥ 10⁶ messages/s.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use spair::signal::bag::writer::{self as ros1, BagWriter, MsgBuf};
use spair::signal::bag::Bag;
use spair::signal::ros2::cdr::CdrBuf;
use spair::signal::ros2::writer::{self, Layout, McapWriter};
use spair::signal::ros2::McapRecording;
use std::hint::black_box;
use std::time::Duration;

const N: u32 = 100_000;
const T0: f64 = 1_700_000_000.0;

fn values(k: u32) -> [f64; 6] {
    let f = k as f64 * 1e-3;
    [f.sin(), f.cos(), -f, 0.1 * f, 0.2, 0.3]
}

fn mcap_file(layout: Layout) -> Vec<u8> {
    let mut w = McapWriter::new(layout, 1 << 20).expect("writer");
    let ty = "geometry_msgs/msg/WrenchStamped";
    let ch = w
        .channel("/ft", ty, &writer::wrench_stamped())
        .expect("channel");
    for k in 0..N {
        let t = T0 + k as f64 * 0.01;
        let m = CdrBuf::new(true).header(t, "ft_sensor").f64s(&values(k));
        w.message(ch, t, &m.bytes).expect("message");
    }
    w.finish().expect("finish")
}

fn ros1_bag() -> Vec<u8> {
    let mut w = BagWriter::new(4096);
    let ty = "geometry_msgs/WrenchStamped";
    let c = w.connection("/ft", ty, &ros1::wrench_stamped());
    for k in 0..N {
        let t = T0 + k as f64 * 0.01;
        let m = MsgBuf::default().header(k, t, "ft_sensor").f64s(&values(k));
        w.message(c, t, m.0);
    }
    w.to_bytes()
}

fn read(c: &mut Criterion) {
    let mut group = c.benchmark_group("read_decode_wrench_stamped");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8))
        .warm_up_time(Duration::from_secs(1))
        .throughput(Throughput::Elements(N as u64));
    let mut layouts = vec![("mcap_chunked", Layout::Chunked)];
    #[cfg(feature = "compression")]
    layouts.push(("mcap_zstd", Layout::Zstd));
    // Both readers open a file (in the page cache after the first iteration).
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, layout) in layouts {
        let path = dir.path().join(format!("{name}.mcap"));
        std::fs::write(&path, mcap_file(layout)).expect("write");
        group.bench_function(name, |b| {
            b.iter(|| {
                let rec = McapRecording::open(&path).expect("read");
                let msgs = rec.decode_topic("/ft").expect("decode");
                black_box(msgs.len())
            })
        });
    }
    let path = dir.path().join("ros1.bag");
    std::fs::write(&path, ros1_bag()).expect("write");
    group.bench_function("ros1_bag", |b| {
        b.iter(|| {
            let rec = Bag::open(&path).expect("read");
            let msgs = rec.decode_topic("/ft").expect("decode");
            black_box(msgs.len())
        })
    });
    group.finish();
}

criterion_group!(benches, read);
criterion_main!(benches);
