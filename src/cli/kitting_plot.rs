//! `spair kitting plot`: end-effector trajectories of recorded kitting runs in
//! two projections (top x–y, side x–z), coloured by skill, with the rows of an
//! injected anomaly drawn as anomaly segments and their onsets marked (see
//! [`spair::plot::plot_trajectories`]).

use anyhow::Context;
use clap::Args;
use spair::plot::{plot_trajectories, Marker, SeriesKind, TrajectorySeries};
use spair::signal::{read_csv, CsvSpec};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Arguments of `spair kitting plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    /// Recorded runs (CSV with `ee_x, ee_y, ee_z`, as `spair kitting record` writes).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Column naming the skill of each row (colours).
    #[arg(long, default_value = "skill")]
    pub skill_column: String,
    /// Integer column, non-zero while an anomaly is active (used when present).
    #[arg(long, default_value = "anomaly")]
    pub anomaly_column: String,
    /// Time column.
    #[arg(long, default_value = "time")]
    pub time_column: String,
    /// Output SVG.
    #[arg(long)]
    pub out: PathBuf,
}

fn header_has(path: &Path, column: &str) -> anyhow::Result<bool> {
    let f = std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let mut line = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut line)
        .with_context(|| format!("reading the header of {}", path.display()))?;
    Ok(line.trim_end().split(',').any(|c| c.trim() == column))
}

/// Run `spair kitting plot`.
pub fn run(args: PlotArgs) -> anyhow::Result<std::process::ExitCode> {
    let mut skills: Vec<String> = Vec::new();
    let mut series = Vec::new();
    let mut markers = Vec::new();
    for f in &args.files {
        let anomaly = header_has(f, &args.anomaly_column)?;
        let spec = CsvSpec {
            columns: Some(vec!["ee_x".into(), "ee_y".into(), "ee_z".into()]),
            time_column: args.time_column.clone(),
            label_columns: if anomaly {
                vec![args.anomaly_column.clone()]
            } else {
                Vec::new()
            },
            text_columns: vec![args.skill_column.clone()],
        };
        let rec = read_csv(f, &spec)?;
        let n = rec.series.len();
        let label = rec.texts.first().cloned().unwrap_or_default();
        let flag = rec.labels.first().cloned().unwrap_or_else(|| vec![0; n]);
        let stem = f
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let p = |t: usize| -> [f64; 3] {
            let r = rec.series.row(t);
            [r[0], r[1], r[2]]
        };
        // Contiguous pieces of constant (skill, anomaly); each starts at the
        // previous piece's last point so the polyline stays connected.
        let mut start = 0;
        for t in 1..=n {
            if t < n && label[t] == label[start] && (flag[t] != 0) == (flag[start] != 0) {
                continue;
            }
            let from = start.saturating_sub(1);
            let points: Vec<[f64; 3]> = (from..t).map(p).collect();
            let (name, kind) = if flag[start] != 0 {
                markers.push(Marker {
                    at: p(start),
                    label: format!("{stem}: anomaly in {}", label[start]),
                });
                ("anomaly".to_string(), SeriesKind::Anomaly)
            } else {
                let i = match skills.iter().position(|s| *s == label[start]) {
                    Some(i) => i,
                    None => {
                        skills.push(label[start].clone());
                        skills.len() - 1
                    }
                };
                (label[start].clone(), SeriesKind::Skill(i))
            };
            series.push(TrajectorySeries { name, points, kind });
            start = t;
        }
    }
    let title = if args.files.len() == 1 {
        format!("end-effector trajectory: {}", args.files[0].display())
    } else {
        format!("end-effector trajectories: {} runs", args.files.len())
    };
    plot_trajectories(&args.out, &title, &series, &markers)?;
    println!(
        "wrote {} ({} runs, {} skills, {} anomaly onsets)",
        args.out.display(),
        args.files.len(),
        skills.len(),
        markers.len()
    );
    Ok(std::process::ExitCode::SUCCESS)
}
