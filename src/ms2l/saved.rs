//! π_p and π_r as versioned model files ([`crate::model_file`]): a trained
//! pair a user keeps and drives with later.
//!
//! A model directory holds two files:
//! * [`PI_P_FILE`] (`spair.ms2l.pi_p`): π_p's architecture ([`NavArch`]:
//!   image size, the planes it reads, channels, hidden widths), the
//!   [`FeatureSpec`] — how an observation becomes its input and its outputs
//!   commands (the grey offset, the inverse-depth scale, the sonar range, the
//!   velocity box) — where it was trained ([`Provenance`]), and the weights;
//! * [`PI_R_FILE`] (`spair.ms2l.pi_r`): π_r's widths, the digest of the π_p
//!   whose features it reads, and its weights.
//!
//! Loading checks each file's kind and version, every tensor's length against
//! the architecture, that π_r belongs to this π_p (widths and digest), and
//! [`SavedPolicies::check_world`] that the world of a run produces the input
//! the model was trained on. Any mismatch is an error naming the file; no
//! field has a default.

use super::features::{EXTRA, GREY_OFFSET, PLANES, Z0};
use super::net::{NavArch, NavPolicy, NetParams, RecordingPolicy};
use super::{V_MAX, W_MAX};
use crate::model_file::{self, ModelFileError, ModelFormat, ModelProblem};
use crate::sim::ms2l::{Ms2lWorld, WorldKind};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// π_p's file in a model directory.
pub const PI_P_FILE: &str = "pi_p.model.json";
/// π_r's file in a model directory.
pub const PI_R_FILE: &str = "pi_r.model.json";

/// How an observation becomes π_p's input and π_p's output a command
/// ([`super::features`]): `g − grey_offset`, `min(z₀/z, 1)`,
/// `sonar / sonar_max_range`; commands `(v/v_max, ω/w_max)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// Camera image `[width, height]`.
    pub image: [usize; 2],
    /// Image planes in the input (grey, inverse depth).
    pub planes: usize,
    /// Non-image inputs (the sonars).
    pub extra: usize,
    /// Subtracted from every grey level.
    pub grey_offset: f32,
    /// Depth at which the inverse-depth plane saturates, m.
    pub inverse_depth_z0: f32,
    /// Sonar range the readings are divided by, m.
    pub sonar_max_range: f64,
    /// Linear velocity of a normalised 1, m/s.
    pub v_max: f64,
    /// Angular velocity of a normalised 1, rad/s.
    pub w_max: f64,
}

impl FeatureSpec {
    /// The input `world`'s sensors give the networks.
    pub fn of(world: &Ms2lWorld) -> Self {
        let cam = world.grey.params;
        Self {
            image: [cam.width, cam.height],
            planes: PLANES,
            extra: EXTRA,
            grey_offset: GREY_OFFSET,
            inverse_depth_z0: Z0,
            sonar_max_range: world.sonar.params.max_range,
            v_max: V_MAX,
            w_max: W_MAX,
        }
    }
}

/// Where and how the models were trained (for `ms2l run`'s defaults).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Training world.
    pub world: WorldKind,
    /// Seed of the experiment.
    pub seed: u64,
    /// DAgger iterations.
    pub iterations: usize,
    /// Length of each collection run, s.
    pub iteration_seconds: f64,
    /// Test runs per world of the experiment.
    pub test_runs: usize,
    /// Length of each test run, s.
    pub test_seconds: f64,
    /// Recording threshold β.
    pub beta: f64,
}

/// The payload of [`PI_P_FILE`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NavPolicyFile {
    /// The input it reads.
    pub features: FeatureSpec,
    /// Its architecture.
    pub arch: NavArch,
    /// Where it was trained.
    pub trained: Provenance,
    /// Digest of the weights (FNV-1a over their bits).
    pub digest: String,
    /// Weight tensors ([`NavPolicy::tensors`]).
    pub tensors: Vec<Vec<f32>>,
}

impl NavPolicyFile {
    /// The policy, or what does not fit.
    fn policy(&self) -> Result<NavPolicy, String> {
        let pi_p = NavPolicy::from_tensors(&self.arch, self.tensors.clone())?;
        let f = &self.features;
        if f.image != self.arch.image || f.planes != PLANES || f.extra != EXTRA {
            return Err(format!(
                "features are {} planes of {:?} and {} more, the network reads {} planes of {:?} and {EXTRA} more",
                f.planes, f.image, f.extra, PLANES, self.arch.image
            ));
        }
        if pi_p.digest() != self.digest {
            return Err(format!(
                "the weights' digest is {}, the file says {}",
                pi_p.digest(),
                self.digest
            ));
        }
        Ok(pi_p)
    }
}

impl ModelFormat for NavPolicyFile {
    const FORMAT: &'static str = "spair.ms2l.pi_p";
    const VERSION: u32 = 1;

    fn validate(&self) -> Result<(), ModelProblem> {
        self.policy().map(|_| ()).map_err(ModelProblem)
    }
}

/// The payload of [`PI_R_FILE`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordingPolicyFile {
    /// Input width (π_p's last hidden layer).
    pub input: usize,
    /// Hidden width.
    pub hidden: usize,
    /// Digest of the π_p whose features it reads.
    pub pi_p_digest: String,
    /// Weight tensors ([`RecordingPolicy::tensors`]).
    pub tensors: Vec<Vec<f32>>,
}

impl RecordingPolicyFile {
    fn policy(&self) -> Result<RecordingPolicy, String> {
        RecordingPolicy::from_tensors(self.input, self.hidden, self.tensors.clone())
    }
}

impl ModelFormat for RecordingPolicyFile {
    const FORMAT: &'static str = "spair.ms2l.pi_r";
    const VERSION: u32 = 1;

    fn validate(&self) -> Result<(), ModelProblem> {
        self.policy().map(|_| ()).map_err(ModelProblem)
    }
}

/// A trained pair with what it needs to drive.
#[derive(Debug, Clone, PartialEq)]
pub struct SavedPolicies {
    /// Navigation policy.
    pub pi_p: NavPolicy,
    /// Recording policy.
    pub pi_r: RecordingPolicy,
    /// The input π_p reads.
    pub features: FeatureSpec,
    /// Where they were trained.
    pub trained: Provenance,
}

/// The error of file `path` of kind `format`.
fn invalid(path: &Path, format: &str, problem: String) -> ModelFileError {
    ModelFileError::Invalid {
        path: path.to_path_buf(),
        format: format.into(),
        problem,
    }
}

impl SavedPolicies {
    /// Write [`PI_P_FILE`] and [`PI_R_FILE`] into `dir` (atomically each).
    pub fn save(&self, dir: &Path) -> Result<(), ModelFileError> {
        let p = NavPolicyFile {
            features: self.features,
            arch: self.pi_p.arch(),
            trained: self.trained,
            digest: self.pi_p.digest(),
            tensors: self.pi_p.tensors(),
        };
        let r = RecordingPolicyFile {
            input: self.pi_r.input_len(),
            hidden: self.pi_r.hidden(),
            pi_p_digest: p.digest.clone(),
            tensors: self.pi_r.tensors(),
        };
        model_file::save(&dir.join(PI_P_FILE), &p)?;
        model_file::save(&dir.join(PI_R_FILE), &r)
    }

    /// Read the pair from `dir`, checking that π_r belongs to π_p.
    pub fn load(dir: &Path) -> Result<Self, ModelFileError> {
        let (pp, rp) = (dir.join(PI_P_FILE), dir.join(PI_R_FILE));
        let p: NavPolicyFile = model_file::load(&pp)?;
        let r: RecordingPolicyFile = model_file::load(&rp)?;
        let pi_p = p
            .policy()
            .map_err(|e| invalid(&pp, NavPolicyFile::FORMAT, e))?;
        let pi_r = r
            .policy()
            .map_err(|e| invalid(&rp, RecordingPolicyFile::FORMAT, e))?;
        let bad_r = |problem| invalid(&rp, RecordingPolicyFile::FORMAT, problem);
        if r.input != p.arch.hidden[1] {
            return Err(bad_r(format!(
                "reads {} features, but π_p in {} gives {}",
                r.input,
                pp.display(),
                p.arch.hidden[1]
            )));
        }
        if r.pi_p_digest != p.digest {
            return Err(bad_r(format!(
                "was trained on the features of π_p {}, but {} holds π_p {}",
                r.pi_p_digest,
                pp.display(),
                p.digest
            )));
        }
        Ok(Self {
            pi_p,
            pi_r,
            features: p.features,
            trained: p.trained,
        })
    }

    /// Whether a run in `world` with networks `net` gives π_p the input it
    /// was trained on (π_p's file `dir/PI_P_FILE` named in the error).
    pub fn check_world(
        &self,
        dir: &Path,
        world: &Ms2lWorld,
        net: Option<&NetParams>,
    ) -> Result<(), ModelFileError> {
        let bad = |problem| invalid(&dir.join(PI_P_FILE), NavPolicyFile::FORMAT, problem);
        let run = FeatureSpec::of(world);
        if run != self.features {
            return Err(bad(format!(
                "was trained on features {:?}, but world `{}` gives {:?}",
                self.features,
                world.kind.name(),
                run
            )));
        }
        if let Some(net) = net {
            let (want, have) = (NavArch::of(net), self.pi_p.arch());
            if want != have {
                return Err(bad(format!(
                    "has architecture {have:?}, but the run's `net` settings ask for {want:?}"
                )));
            }
        }
        Ok(())
    }
}
