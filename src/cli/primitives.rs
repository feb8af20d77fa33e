//! `spair primitives`: learn DMP-based IMPs and the task graph from labelled
//! demonstrations, roll a primitive out, draw the task graph.

use anyhow::{bail, Context};
use clap::{Args, Subcommand, ValueEnum};
use spair::model_file::write_atomic;
use spair::primitive::{DmpParams, FitMethod, RolloutSpec, Trajectory};
use spair::signal::{read_csv, CsvSpec};
use spair::task::{dot, label_path, read_labels, svg, ImpLibrary, LabelledDemo, LearnParams};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `spair primitives`.
#[derive(Debug, Args)]
pub struct PrimitivesArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: PrimitivesCommand,
}

/// The `spair primitives` subcommands.
#[derive(Debug, Subcommand)]
pub enum PrimitivesCommand {
    /// Learn one DMP per segmentation state and the task graph into an IMP library.
    Learn(LearnArgs),
    /// Roll one primitive out to a CSV trajectory.
    Rollout(RolloutArgs),
    /// Draw the task graph as SVG or Graphviz DOT (chosen by the file extension).
    Graph(GraphArgs),
}

/// How the forcing-term weights are fitted.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum FitChoice {
    /// Ridge regression (one shared Cholesky solve); the default.
    Ridge,
    /// Locally weighted regression (Ijspeert 2013 eq. 2.14).
    Lwr,
}

/// Arguments of `spair primitives learn`.
#[derive(Debug, Args)]
pub struct LearnArgs {
    /// Demonstration CSV files (header line, a `time` column).
    #[arg(required = true)]
    pub demos: Vec<PathBuf>,
    /// Folder holding `<demo-file-stem>.labels.csv` (columns `time,state`) per demo.
    #[arg(long)]
    pub labels: PathBuf,
    /// Joint-space columns, comma separated, learned as one multi-DoF DMP.
    #[arg(long, value_delimiter = ',')]
    pub columns: Vec<String>,
    /// Cartesian pose columns `x,y,z,qx,qy,qz,qw` (quaternion in ROS order).
    #[arg(long, value_delimiter = ',')]
    pub cartesian: Option<Vec<String>>,
    /// Number of Gaussian basis functions per DMP.
    #[arg(long, default_value_t = 50)]
    pub basis: usize,
    /// Weight fitting method.
    #[arg(long, value_enum, default_value = "ridge")]
    pub fit: FitChoice,
    /// Relative ridge regulariser.
    #[arg(long, default_value_t = 1e-6)]
    pub lambda: f64,
    /// Shortest segment used (rows, including the boundary row shared with the next).
    #[arg(long, default_value_t = 3)]
    pub min_samples: usize,
    /// Output library file.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `spair primitives rollout`.
#[derive(Debug, Args)]
pub struct RolloutArgs {
    /// IMP library written by `spair primitives learn`.
    pub model: PathBuf,
    /// Primitive id (the segmentation state).
    #[arg(long)]
    pub primitive: u32,
    /// Start, one value per column (default: the demonstrations' mean start).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub start: Option<Vec<f64>>,
    /// Goal, one value per column (default: the demonstrations' mean goal).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub goal: Option<Vec<f64>>,
    /// Duration in seconds (default: the demonstrations' mean duration).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Sample period in seconds.
    #[arg(long, default_value_t = 0.01)]
    pub dt: f64,
    /// Output CSV trajectory (`time` then the primitive's columns).
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `spair primitives graph`.
#[derive(Debug, Args)]
pub struct GraphArgs {
    /// IMP library written by `spair primitives learn`.
    pub model: PathBuf,
    /// Output file: `.svg` (drawn by spair) or `.dot` (Graphviz).
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `spair primitives`.
pub fn run(args: PrimitivesArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        PrimitivesCommand::Learn(a) => learn(a),
        PrimitivesCommand::Rollout(a) => rollout(a),
        PrimitivesCommand::Graph(a) => graph(a),
    }
}

fn learn(a: LearnArgs) -> anyhow::Result<ExitCode> {
    if a.columns.is_empty() && a.cartesian.is_none() {
        bail!("give --columns and/or --cartesian: nothing to learn");
    }
    let mut wanted = a.columns.clone();
    wanted.extend(a.cartesian.iter().flatten().cloned());
    let spec = CsvSpec {
        columns: Some(wanted),
        ..CsvSpec::default()
    };
    let mut demos = Vec::new();
    for path in &a.demos {
        let rec = read_csv(path, &spec)?;
        let lp = label_path(&a.labels, path);
        if !lp.is_file() {
            bail!(
                "{}: label file for demonstration {} not found (expected `{}` as written by `spair segment`)",
                lp.display(),
                path.display(),
                lp.file_name().map(|n| n.to_string_lossy()).unwrap_or_default()
            );
        }
        let labels = read_labels(&lp)?;
        demos.push(LabelledDemo {
            path: path.clone(),
            series: rec.series,
            labels,
        });
    }
    let params = LearnParams {
        dmp: DmpParams::default()
            .n_basis(a.basis)
            .fit(match a.fit {
                FitChoice::Ridge => FitMethod::Ridge { lambda: a.lambda },
                FitChoice::Lwr => FitMethod::Lwr,
            })
            .check()?,
        columns: a.columns,
        cartesian: a.cartesian,
        min_segment_samples: a.min_samples,
    };
    let lib = ImpLibrary::learn(&demos, &params)?;
    for w in &lib.warnings {
        eprintln!("warning: {w}");
    }
    lib.save(&a.out)?;
    println!(
        "{} primitives from {} demonstrations -> {}",
        lib.imps.len(),
        demos.len(),
        a.out.display()
    );
    println!("primitive  segments  duration [s]  node");
    for imp in &lib.imps {
        let s = &imp.primitive.stats;
        println!(
            "{:>9}  {:>8}  {:>6.3} ± {:<5.3}  {}",
            imp.id, s.count, s.duration_mean, s.duration_std, imp.node
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn trajectory_csv(t: &Trajectory) -> String {
    let mut s = String::from("time");
    for c in &t.columns {
        s.push(',');
        s.push_str(c);
    }
    s.push('\n');
    for (k, time) in t.time.iter().enumerate() {
        let _ = write!(s, "{time}");
        for v in t.row(k) {
            let _ = write!(s, ",{v}");
        }
        s.push('\n');
    }
    s
}

fn rollout(a: RolloutArgs) -> anyhow::Result<ExitCode> {
    let lib = ImpLibrary::load(&a.model)?;
    let imp = match lib.imp(a.primitive) {
        Some(i) => i,
        None => {
            let ids: Vec<String> = lib.imps.iter().map(|i| i.id.to_string()).collect();
            bail!(
                "{}: no primitive {} (the library has {})",
                a.model.display(),
                a.primitive,
                ids.join(", ")
            );
        }
    };
    let spec = RolloutSpec {
        start: a.start,
        goal: a.goal,
        duration: a.duration,
        dt: a.dt,
    };
    let traj = imp.primitive.rollout(&spec).with_context(|| {
        format!(
            "primitive {} (columns {})",
            imp.id,
            imp.primitive.columns.join(",")
        )
    })?;
    write_atomic(&a.out, trajectory_csv(&traj).as_bytes())?;
    println!(
        "primitive {}: {} samples over {:.3} s -> {}",
        imp.id,
        traj.time.len(),
        traj.time.last().copied().unwrap_or(0.0),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn extension(p: &Path) -> String {
    p.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default()
}

fn graph(a: GraphArgs) -> anyhow::Result<ExitCode> {
    let lib = ImpLibrary::load(&a.model)?;
    let text = match extension(&a.out).as_str() {
        "svg" => svg::to_svg(&lib.graph)?,
        "dot" | "gv" => dot::to_dot(&lib.graph),
        other => bail!(
            "{}: unknown graph format `{other}` (use .svg or .dot)",
            a.out.display()
        ),
    };
    write_atomic(&a.out, text.as_bytes())?;
    println!(
        "task graph: {} nodes, {} edges -> {}",
        lib.graph.nodes().len(),
        lib.graph.edges().len(),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}
