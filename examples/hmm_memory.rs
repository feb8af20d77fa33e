//! Peak memory of the Gibbs sampler on one long sequence: 10⁶ samples, d = 6,
//! VAR(1) with affine term, L = 20 (the memory bound of docs/speed.md).
//!
//! ```sh
//! cargo run --example hmm_memory                 # 1 000 000 samples, L = 20, 2 sweeps
//! cargo run --example hmm_memory -- 200000 40 3  # samples, L, sweeps
//! ```
//!
//! Prints the peak resident set size (`VmHWM` of /proc/self/status, Linux) after
//! the data are built and after the sweeps, and the time per sweep.

use spair::hmm::sampler::{data_prior, Chain};
use spair::hmm::synthetic::switching_var;
use spair::hmm::{Design, HdpVarHmmParams};
use std::error::Error;
use std::time::Instant;

/// `VmHWM` (peak resident set) in MB, if the kernel reports it.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn arg(i: usize, default: usize) -> Result<usize, Box<dyn Error>> {
    Ok(match std::env::args().nth(i) {
        Some(v) => v.parse()?,
        None => default,
    })
}

fn main() -> Result<(), Box<dyn Error>> {
    let (n, l, sweeps) = (arg(1, 1_000_000)?, arg(2, 20)?, arg(3, 2)?);
    let designs = {
        let seq = switching_var(1, n + 1, 6, 5, 50, 400);
        vec![Design::from_rows(&seq.data, 6, 1, true)?]
    };
    println!("data: {n} samples, d = 6, peak RSS {:?} MB", peak_rss_mb());
    let params = HdpVarHmmParams::default().truncation(l).seed(1).check()?;
    let prior = data_prior(&designs, &params)?;
    let mut chain = Chain::new(&designs, &params, &prior, 0)?;
    let start = Instant::now();
    for _ in 0..sweeps {
        chain.sweep()?;
    }
    let per_sweep = start.elapsed().as_secs_f64() / sweeps.max(1) as f64;
    println!(
        "L = {l}: {sweeps} sweeps, {:.3} s per sweep ({:.1} ns per (sample, state)), peak RSS {:?} MB",
        per_sweep,
        per_sweep * 1e9 / (n * l) as f64,
        peak_rss_mb()
    );
    Ok(())
}
