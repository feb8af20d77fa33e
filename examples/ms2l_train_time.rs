//! Time one DAgger iteration's training at full length (issue 19 item 6):
//! π_p on 2 500 random samples, 60 epochs of batch 64, then π_r on its
//! features, as `spair::ms2l::dagger::train_policies` does. Prints the wall
//! times. `cargo run --example ms2l_train_time [--profile dev] -- [SAMPLES] [EPOCHS]`.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use spair::ms2l::net::{NavPolicy, NetParams, RecordingPolicy};
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).map(|a| a.parse::<usize>());
    let n = args.next().transpose()?.unwrap_or(2500);
    let epochs = args.next().transpose()?.unwrap_or(60);
    let p = NetParams {
        epochs,
        ..NetParams::default()
    };
    let mut rng = StdRng::seed_from_u64(0);
    let dim = p.input_len();
    let xs: Vec<Vec<f32>> = (0..n)
        .map(|_| (0..dim).map(|_| rng.random_range(-0.5..0.5)).collect())
        .collect();
    let ys: Vec<[f32; 2]> = (0..n)
        .map(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
        .collect();
    let start = Instant::now();
    let (pi_p, loss_p) = NavPolicy::train(&p, (&xs, &ys), None, &mut rng)?;
    let t_p = start.elapsed();
    let (pred, feats) = pi_p.predict(&xs)?;
    let eps: Vec<bool> = pred.iter().zip(&ys).map(|(a, y)| a[0] > y[0]).collect();
    let (_, loss_r) = RecordingPolicy::train(&p, (&feats, &eps), None, &mut rng)?;
    let t_all = start.elapsed();
    println!("{n} samples × {epochs} epochs (batch {}):", p.batch);
    println!("  π_p train {:.2} s (loss {loss_p:.4})", t_p.as_secs_f64());
    println!(
        "  π_p + predict + π_r {:.2} s (π_r loss {loss_r:.4})",
        t_all.as_secs_f64()
    );
    Ok(())
}
