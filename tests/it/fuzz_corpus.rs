//! The fuzz targets' inputs as ordinary tests: every file of the committed
//! cargo-fuzz corpus (`fuzz/corpus/TARGET/`) and of the crash regressions
//! (`fuzz/regressions/TARGET/`) is replayed through the same entry points
//! ([`spair::fuzz_harness`]), and proptest feeds each target random bytes and
//! random mutations of its corpus (CI cannot afford cargo-fuzz's sanitizer
//! build, so this is what CI fuzzes with; see README).

use proptest::prelude::*;
use std::path::{Path, PathBuf};

type Harness = fn(&[u8]);

const TARGETS: [(&str, Harness); 8] = [
    ("csv", spair::fuzz_harness::csv),
    ("stream", spair::fuzz_harness::stream),
    ("urdf", spair::fuzz_harness::urdf),
    ("map", spair::fuzz_harness::map),
    ("topo", spair::fuzz_harness::topo),
    ("model", spair::fuzz_harness::model),
    ("bag", spair::fuzz_harness::bag),
    ("mcap", spair::fuzz_harness::mcap),
];

fn files(kind: &str, target: &str) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz")
        .join(kind)
        .join(target);
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

fn seeds(target: &str) -> Vec<Vec<u8>> {
    files("corpus", target)
        .iter()
        .filter_map(|p| std::fs::read(p).ok())
        .filter(|b| b.len() <= 64 * 1024)
        .collect()
}

#[test]
fn corpus_and_regressions_replay_without_panics() {
    let mut n = 0;
    for (target, run) in TARGETS {
        let corpus = files("corpus", target);
        assert!(!corpus.is_empty(), "no corpus for fuzz target `{target}`");
        for p in corpus.iter().chain(&files("regressions", target)) {
            let bytes = std::fs::read(p).unwrap();
            let r = std::panic::catch_unwind(|| run(&bytes));
            assert!(
                r.is_ok(),
                "fuzz target `{target}` panics on {}",
                p.display()
            );
            n += 1;
        }
    }
    assert!(n >= 7);
}

/// Apply `(position, op, byte)` edits: 0 = overwrite, 1 = insert, 2 = delete.
fn mutate(mut b: Vec<u8>, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    for &(pos, op, byte) in edits {
        let at = if b.is_empty() { 0 } else { pos % (b.len() + 1) };
        match op % 3 {
            0 if at < b.len() => b[at] = byte,
            1 => b.insert(at, byte),
            2 if at < b.len() => {
                b.remove(at);
            }
            _ => b.push(byte),
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..8)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(target in 0..TARGETS.len(), bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        (TARGETS[target].1)(&bytes);
    }

    #[test]
    fn mutated_corpus_never_panics(target in 0..TARGETS.len(), pick in any::<usize>(), e in edits()) {
        let (name, run) = TARGETS[target];
        let s = seeds(name);
        prop_assume!(!s.is_empty());
        let input = mutate(s[pick % s.len()].clone(), &e);
        run(&input);
    }
}
