//! `spair demo synth`: generate the synthetic demonstration set shipped in `demos/`.

use anyhow::Context;
use clap::{Args, Subcommand};
use spair::hmm::synthetic::switching_var;
use spair::model_file::write_atomic;
use std::path::PathBuf;

/// Arguments of `spair demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// What to generate.
    #[command(subcommand)]
    pub what: DemoCommand,
}

/// Demo data generators.
#[derive(Debug, Subcommand)]
pub enum DemoCommand {
    /// Switching VAR(1) sequences with a known `mode` column (see `spair::hmm::synthetic`).
    Synth {
        /// Number of sequences.
        #[arg(long, default_value_t = 4)]
        sequences: usize,
        /// Samples per sequence.
        #[arg(long, default_value_t = 1500)]
        samples: usize,
        /// Signal dimension.
        #[arg(long, default_value_t = 6)]
        dim: usize,
        /// Number of modes.
        #[arg(long, default_value_t = 4)]
        modes: usize,
        /// Sampling rate (Hz).
        #[arg(long, default_value_t = 100.0)]
        rate: f64,
        /// Seed.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Run `spair demo`.
pub fn run(args: DemoArgs) -> anyhow::Result<std::process::ExitCode> {
    match args.what {
        DemoCommand::Synth {
            sequences,
            samples,
            dim,
            modes,
            rate,
            seed,
            out,
        } => {
            anyhow::ensure!(rate > 0.0 && rate.is_finite(), "--rate must be > 0");
            anyhow::ensure!(
                modes >= 1 && dim >= 1 && samples >= 2,
                "need modes, dim ≥ 1 and samples ≥ 2"
            );
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            for s in 0..sequences {
                let seq = switching_var(seed * 1000 + s as u64, samples, dim, modes, 100, 400);
                let mut w = csv::Writer::from_writer(Vec::new());
                let mut header = vec!["time".to_string()];
                header.extend((0..dim).map(|i| format!("y{i}")));
                header.push("mode".into());
                w.write_record(&header)?;
                for t in 0..samples {
                    let mut row = vec![format!("{:.3}", t as f64 / rate)];
                    row.extend(
                        seq.data[t * dim..(t + 1) * dim]
                            .iter()
                            .map(|v| format!("{v:.6}")),
                    );
                    row.push(seq.modes[t].to_string());
                    w.write_record(&row)?;
                }
                let bytes = w.into_inner().map_err(|e| anyhow::anyhow!("{e}"))?;
                write_atomic(&out.join(format!("synth-{s:02}.csv")), &bytes)?;
            }
            println!("wrote {sequences} sequences to {}", out.display());
            Ok(std::process::ExitCode::SUCCESS)
        }
    }
}
