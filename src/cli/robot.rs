//! `spair robot`: forward and inverse kinematics, model information and an IK
//! benchmark on a URDF (see [`spair::robot`]).

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::SeedableRng;
use spair::robot::report::SPAIR_VERSION;
use spair::robot::{
    self, Chain, IkEvalReport, IkParams, IkReport, IkTarget, JointKind, ModelReport, PoseReport,
    RobotModel,
};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// Arguments of `spair robot`.
#[derive(Debug, Args)]
pub struct RobotArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: RobotCommand,
}

/// The `spair robot` subcommands.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Pose of one link in another's frame, as JSON (position m, quaternion [x,y,z,w]).
    Fk(FkArgs),
    /// Joint values that put a link at a target pose (or position), as JSON; exits
    /// with status 1 when the solver did not converge.
    Ik(IkArgs),
    /// Links, joints, limits and chains of a URDF.
    Info(InfoArgs),
    /// IK success rate and timing on random reachable poses, as JSON.
    IkEval(IkEvalArgs),
}

/// The chain of a command: a URDF and two of its links.
#[derive(Debug, Args)]
pub struct ChainArgs {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Base link: poses are expressed in its frame.
    #[arg(long)]
    pub from: String,
    /// Tip link.
    #[arg(long)]
    pub to: String,
}

/// Arguments of `spair robot fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    /// URDF and links.
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Joint values `name=value,...` (rad or m); chain joints not named are 0, moving
    /// joints of the model off the chain are ignored, any other name is an error.
    #[arg(long, default_value = "")]
    pub joints: String,
}

/// Arguments of `spair robot ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    /// URDF and links.
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Target `x,y,z,qx,qy,qz,qw` (pose) or `x,y,z` (position only), in the `--from` frame.
    #[arg(long, allow_hyphen_values = true)]
    pub target: String,
    /// Start configuration `name=value,...` (others 0, clamped into the limits).
    #[arg(long, default_value = "")]
    pub seed_joints: String,
    /// Seed of the random restarts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Position (m) and orientation (rad) tolerance.
    #[arg(long, default_value_t = 1e-5)]
    pub tolerance: f64,
    /// Most attempts (the seed, then random restarts).
    #[arg(long, default_value_t = 200)]
    pub attempts: usize,
    /// Wall-clock budget in ms (none by default, which keeps results reproducible).
    #[arg(long)]
    pub budget_ms: Option<f64>,
}

/// Arguments of `spair robot info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The URDF file.
    pub urdf: PathBuf,
    /// Print JSON instead of tables.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `spair robot ik-eval`.
#[derive(Debug, Args)]
pub struct IkEvalArgs {
    /// URDF and links.
    #[command(flatten)]
    pub chain: ChainArgs,
    /// Number of random target poses.
    #[arg(long, default_value_t = 10_000)]
    pub poses: usize,
    /// Seed of the targets, start configurations and restarts.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Position (m) and orientation (rad) tolerance.
    #[arg(long, default_value_t = 1e-5)]
    pub tolerance: f64,
    /// Time budget per solve in ms (TRAC-IK's benchmark uses 5 ms).
    #[arg(long, default_value_t = 5.0)]
    pub budget_ms: f64,
    /// Solve position-only targets instead of full poses.
    #[arg(long)]
    pub position_only: bool,
}

/// Run `spair robot`.
pub fn run(args: RobotArgs) -> anyhow::Result<ExitCode> {
    match args.command {
        RobotCommand::Fk(a) => fk(a),
        RobotCommand::Ik(a) => ik(a),
        RobotCommand::Info(a) => info(a),
        RobotCommand::IkEval(a) => ik_eval(a),
    }
}

/// The model of `c.urdf` and its chain from `c.from` to `c.to`.
fn load_chain(c: &ChainArgs) -> anyhow::Result<(RobotModel, Chain)> {
    let model = RobotModel::load(&c.urdf)?;
    let chain = model
        .chain(&c.from, &c.to)
        .with_context(|| format!("{}", c.urdf.display()))?;
    Ok((model, chain))
}

/// Parse `name=value,name=value`; each name must be a moving joint of the model;
/// only the chain's joints are used.
fn parse_named(model: &RobotModel, chain: &Chain, s: &str) -> anyhow::Result<Vec<f64>> {
    let mut named = Vec::new();
    for item in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
        let Some((name, value)) = item.split_once('=') else {
            bail!("bad joint assignment `{item}`: expected name=value");
        };
        let name = name.trim();
        let v: f64 = value
            .trim()
            .parse()
            .with_context(|| format!("joint `{name}`: `{}` is not a number", value.trim()))?;
        if !v.is_finite() {
            bail!("joint `{name}`: value {v} is not finite");
        }
        match model.joint(name) {
            Some(j) if j.kind.is_moving() => {}
            _ => bail!(robot::RobotError::UnknownJoint {
                context: format!("robot `{}`", model.name()),
                joint: name.to_string(),
            }),
        }
        if chain.joint_names().contains(&name) {
            named.push((name.to_string(), v));
        }
    }
    Ok(chain.joints_from_named(&named)?)
}

/// Parse `--target`: 7 finite values (a pose) or 3 (a position).
fn parse_target(s: &str) -> anyhow::Result<IkTarget> {
    let v: Vec<f64> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .with_context(|| format!("--target: `{}` is not a number", t.trim()))
        })
        .collect::<anyhow::Result<_>>()?;
    match v.len() {
        3 if v.iter().all(|x| x.is_finite()) => {
            Ok(IkTarget::Position(Vector3::new(v[0], v[1], v[2])))
        }
        3 => bail!("--target: values must be finite"),
        7 => Ok(IkTarget::Pose(robot::pose_from_xyz_xyzw(
            [v[0], v[1], v[2]],
            [v[3], v[4], v[5], v[6]],
        )?)),
        n => bail!("--target needs 7 values x,y,z,qx,qy,qz,qw (or 3 for a position), got {n}"),
    }
}

/// A `--budget-ms` value as a duration; it must be finite and > 0.
fn budget(ms: Option<f64>) -> anyhow::Result<Option<Duration>> {
    match ms {
        None => Ok(None),
        Some(m) if m.is_finite() && m > 0.0 => Ok(Some(Duration::from_secs_f64(m / 1e3))),
        Some(m) => bail!("--budget-ms {m} must be finite and > 0"),
    }
}

/// `spair robot fk`: the tip pose as one line of JSON ([`PoseReport`]).
fn fk(a: FkArgs) -> anyhow::Result<ExitCode> {
    let (model, chain) = load_chain(&a.chain)?;
    let q = parse_named(&model, &chain, &a.joints)?;
    let pose = chain.pose(&q)?;
    println!("{}", serde_json::to_string(&PoseReport::new(&pose))?);
    Ok(ExitCode::SUCCESS)
}

/// `spair robot ik`: solve and print the [`IkReport`]; status 1 when not converged.
fn ik(a: IkArgs) -> anyhow::Result<ExitCode> {
    let (model, chain) = load_chain(&a.chain)?;
    let target = parse_target(&a.target)?;
    let seed = parse_named(&model, &chain, &a.seed_joints)?;
    let params = IkParams {
        position_tolerance: a.tolerance,
        orientation_tolerance: a.tolerance,
        max_attempts: a.attempts,
        time_budget: budget(a.budget_ms)?,
        seed: a.seed,
        ..IkParams::default()
    };
    let sol = chain.solve_ik(&target, Some(&seed), &params)?;
    let report = IkReport::new(&chain, &params, &sol)?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(if sol.converged {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Print `text` and a newline; a closed pipe (`| head`) ends quietly.
fn emit(text: &str) -> anyhow::Result<ExitCode> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{text}").and_then(|_| out.flush()) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(ExitCode::SUCCESS),
        Err(e) => Err(e.into()),
    }
}

/// A limit with 4 decimals, `-` when unbounded.
fn fmt_limit(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.4}")
    } else {
        "-".into()
    }
}

/// `spair robot info`: the model's [`ModelReport`] as JSON or as tables.
fn info(a: InfoArgs) -> anyhow::Result<ExitCode> {
    let model = RobotModel::load(&a.urdf)?;
    let report = ModelReport::new(&model);
    if a.json {
        return emit(&serde_json::to_string_pretty(&report)?);
    }
    emit(&info_text(&model, &report)?)
}

/// The tables of `spair robot info`: a summary line, the joints, the links and
/// the chains of `report` (made from `model`).
fn info_text(model: &RobotModel, report: &ModelReport) -> Result<String, std::fmt::Error> {
    let mut o = String::new();
    writeln!(
        o,
        "robot `{}`: {} links, {} joints ({} moving), root `{}`",
        model.name(),
        model.links().len(),
        model.joints().len(),
        model.moving_joints().count(),
        report.root
    )?;
    writeln!(o)?;
    write_joint_table(&mut o, model)?;
    writeln!(o)?;
    writeln!(o, "{:<36} {:>9}", "link", "mass kg")?;
    for l in model.links() {
        writeln!(o, "{:<36} {:>9.4}", l.name, l.mass)?;
    }
    writeln!(o)?;
    writeln!(
        o,
        "chains from `{}` to each leaf link (moving joints):",
        report.root
    )?;
    for c in &report.chains {
        let (leaf, js) = (&c.to, &c.moving_joints);
        writeln!(o, "  {leaf:<34} [{}] {}", js.len(), js.join(" "))?;
    }
    Ok(o)
}

/// The joint table of `spair robot info`: type, links and limits of each joint
/// (`-` for the position limits of fixed joints and for unbounded limits).
fn write_joint_table(o: &mut String, model: &RobotModel) -> std::fmt::Result {
    writeln!(
        o,
        "{:<36} {:<10} {:<28} {:<32} {:>9} {:>9} {:>8} {:>8}",
        "joint", "type", "parent", "child", "lower", "upper", "vel", "effort"
    )?;
    for j in model.joints() {
        let (lo, hi) = if j.kind == JointKind::Fixed {
            ("-".into(), "-".into())
        } else {
            (fmt_limit(j.limits.lower), fmt_limit(j.limits.upper))
        };
        writeln!(
            o,
            "{:<36} {:<10} {:<28} {:<32} {:>9} {:>9} {:>8} {:>8}",
            j.name,
            j.kind.as_str(),
            model.links()[j.parent].name,
            model.links()[j.child].name,
            lo,
            hi,
            fmt_limit(j.limits.velocity),
            fmt_limit(j.limits.effort)
        )?;
    }
    Ok(())
}

/// Solve times (ms), attempts, solved count and limit check of an IK evaluation.
struct IkEvalRun {
    times: Vec<f64>,
    attempts: usize,
    solved: usize,
    within_limits: bool,
}

/// `spair robot ik-eval`: solve `--poses` random reachable targets from random
/// starts and report the [`IkEvalReport`].
fn ik_eval(a: IkEvalArgs) -> anyhow::Result<ExitCode> {
    let (_, chain) = load_chain(&a.chain)?;
    if a.poses == 0 {
        bail!("--poses must be ≥ 1");
    }
    let params = IkParams {
        position_tolerance: a.tolerance,
        orientation_tolerance: a.tolerance,
        max_attempts: 100_000,
        time_budget: budget(Some(a.budget_ms))?,
        seed: a.seed,
        ..IkParams::default()
    };
    params.check()?;
    let run = run_ik_eval(&chain, &params, a.poses, a.position_only)?;
    let report = ik_eval_report(&a, &chain, params, &run);
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(ExitCode::SUCCESS)
}

/// Draw `poses` targets (a random configuration's pose, or its position) and
/// random starts from a `StdRng` seeded by `params.seed`, and time each solve.
fn run_ik_eval(
    chain: &Chain,
    params: &IkParams,
    poses: usize,
    position_only: bool,
) -> anyhow::Result<IkEvalRun> {
    let mut rng = StdRng::seed_from_u64(params.seed);
    let mut run = IkEvalRun {
        times: Vec::with_capacity(poses),
        attempts: 0,
        solved: 0,
        within_limits: true,
    };
    for _ in 0..poses {
        let q_true = chain.random_joints(&mut rng);
        let pose = chain.pose(&q_true)?;
        let target = if position_only {
            IkTarget::Position(pose.translation.vector)
        } else {
            IkTarget::Pose(pose)
        };
        let seed = chain.random_joints(&mut rng);
        let t0 = Instant::now();
        let sol = chain.solve_ik_with_rng(&target, Some(&seed), params, &mut rng)?;
        run.times.push(t0.elapsed().as_secs_f64() * 1e3);
        run.attempts += sol.attempts;
        if sol.converged {
            run.solved += 1;
            run.within_limits &= chain.within_limits(&sol.joints, 1e-12);
        }
    }
    Ok(run)
}

/// The report of `run` (at least one solve), with the arguments `a`.
fn ik_eval_report(
    a: &IkEvalArgs,
    chain: &Chain,
    params: IkParams,
    run: &IkEvalRun,
) -> IkEvalReport {
    let mut sorted = run.times.clone();
    sorted.sort_by(f64::total_cmp);
    let pct =
        |p: f64| sorted[((p * (sorted.len() - 1) as f64).round() as usize).min(sorted.len() - 1)];
    let n = a.poses as f64;
    IkEvalReport {
        budget_ms: a.budget_ms,
        dof: chain.dof(),
        from: chain.from_link().to_string(),
        max_ms: sorted[sorted.len() - 1],
        mean_attempts: run.attempts as f64 / n,
        mean_ms: run.times.iter().sum::<f64>() / n,
        median_ms: pct(0.5),
        p99_ms: pct(0.99),
        params,
        poses: a.poses,
        seed: a.seed,
        solutions_within_limits: run.within_limits,
        solve_rate: run.solved as f64 / n,
        solved: run.solved,
        spair_version: SPAIR_VERSION,
        target: if a.position_only { "position" } else { "pose" },
        to: chain.to_link().to_string(),
        tolerance: a.tolerance,
        urdf: a.chain.urdf.display().to_string(),
    }
}
