//! The per-sample path of `MonitorRunner::observe` allocates nothing (for both
//! threshold kinds, with persistence), counted by a global allocator.

use spair::anomaly::{Detector, Observation};
use spair::hmm::synthetic::switching_var;
use spair::introspect::{train, Detection, MonitorParams, MonitorRunner, Run, ThresholdKind};
use spair::signal::TimeSeries;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

fn allocs() -> usize {
    ALLOCS.with(|c| c.get())
}

#[test]
fn the_counter_counts() {
    let before = allocs();
    let v = std::hint::black_box(vec![1u8; 16]);
    assert!(
        allocs() > before,
        "allocation of {} bytes not counted",
        v.len()
    );
}

#[test]
fn observe_does_not_allocate() {
    let runs: Vec<Run> = (0..6)
        .map(|i| {
            let s = switching_var(10 + i, 400, 3, 2, 40, 120);
            Run {
                name: format!("r{i}"),
                series: TimeSeries::new(
                    (0..400).map(|t| t as f64 * 0.01).collect(),
                    vec!["a".into(), "b".into(), "c".into()],
                    s.data,
                )
                .unwrap(),
                skills: (0..400)
                    .map(|t| if t < 200 { "reach" } else { "push" }.to_string())
                    .collect(),
            }
        })
        .collect();
    let params = MonitorParams::default()
        .hmm(
            spair::hmm::HdpVarHmmParams::monitoring()
                .iterations(10)
                .burn_in(2)
                .check()
                .expect("valid parameters"),
        )
        .downsample(2);
    let model = train(&runs, &params).unwrap();
    let stream = switching_var(99, 2000, 3, 2, 40, 120);
    for threshold in [ThresholdKind::Cumulative, ThresholdKind::Latent] {
        // c huge: no alarm is built (building one allocates its window, by design).
        let det = Detection {
            threshold,
            c: 1e6,
            persistence: 0.05,
            ..model.params.detection()
        };
        let mut m = MonitorRunner::with_detection(&model, det).unwrap();
        let labels = ["reach", "push"];
        // Warm up: both skills seen once (the label buffer reaches its size).
        for (t, l) in labels.iter().enumerate() {
            m.observe(Observation {
                time: t as f64,
                skill: l,
                values: &stream.data[..3],
            });
        }
        let before = allocs();
        let mut modelled = 0;
        for t in 0..2000 {
            let skill = labels[(t / 300) % 2];
            let a = m.observe(Observation {
                time: 10.0 + t as f64 * 0.01,
                skill,
                values: &stream.data[t * 3..(t + 1) * 3],
            });
            assert!(a.is_none());
            modelled += usize::from(m.status().is_some());
        }
        let n = allocs() - before;
        assert!(
            modelled > 1000,
            "{threshold}: only {modelled} modelled samples"
        );
        assert_eq!(n, 0, "{threshold}: {n} allocations in 2000 observe() calls");
    }
}
