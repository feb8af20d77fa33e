//! The sampler recovers a synthetic switching VAR(1), deterministically.

use spair::hmm::metrics::matched_accuracy;
use spair::hmm::synthetic::switching_var;
use spair::hmm::{fit, Design, HdpVarHmmParams};

fn recover(d: usize, modes: usize, seed: u64) -> f64 {
    let seqs: Vec<_> = (0..2)
        .map(|s| switching_var(seed * 10 + s, 1500, d, modes, 80, 250))
        .collect();
    let designs: Vec<Design> = seqs
        .iter()
        .map(|s| Design::from_rows(&s.data, d, 1, true).unwrap())
        .collect();
    let params = HdpVarHmmParams::default()
        .truncation(8)
        .iterations(60)
        .burn_in(20)
        .chains(2)
        .seed(seed);
    let fit = fit(&designs, &params, || {}).unwrap();
    let mut truth = Vec::new();
    let mut pred = Vec::new();
    for (s, z) in seqs.iter().zip(&fit.states) {
        truth.extend(s.modes[1..].iter().map(|&m| m as i64));
        pred.extend_from_slice(z);
    }
    matched_accuracy(&truth, &pred)
}

#[test]
fn recovers_switching_var_d2() {
    let acc = recover(2, 3, 1);
    assert!(acc >= 0.9, "matched accuracy {acc}");
}

#[test]
fn recovers_switching_var_d6() {
    let acc = recover(6, 4, 2);
    assert!(acc >= 0.9, "matched accuracy {acc}");
}

#[test]
fn same_seed_same_output() {
    let s = switching_var(5, 600, 3, 3, 50, 120);
    let designs = vec![Design::from_rows(&s.data, 3, 1, true).unwrap()];
    let params = HdpVarHmmParams::default()
        .truncation(5)
        .iterations(15)
        .burn_in(5)
        .chains(2)
        .seed(42);
    let a = fit(&designs, &params, || {}).unwrap();
    let b = fit(&designs, &params, || {}).unwrap();
    assert_eq!(a.states, b.states);
    assert_eq!(a.model, b.model);
    let c = fit(&designs, &params.clone().seed(43), || {}).unwrap();
    assert_ne!(a.traces[0].log_joint, c.traces[0].log_joint);
}
