//! The observation as the networks' input, two image planes of the grey
//! camera's size and the sonars:
//! 1. the grey image of the left camera (row-major, centred: `g − 0.5`);
//! 2. the stereo depth image resampled (nearest pixel) to the grey image's
//!    size, as inverse depth `min(z₀ / z, 1)` with `z₀ = 0.5` m (the nearest
//!    valid depth) and 0 where stereo found no depth — so a plain wall reads
//!    as free space, as it does for Algorithm 1;
//! 3. the two ultrasonic ranges divided by their maximum.
//!
//! For the default 32 × 32 image: 2 050 inputs. π_p's convolutions read one
//! or both planes ([`super::net::NetInput`]).

use crate::sim::ms2l::{CameraParams, Observation, SonarParams};

/// Number of non-image inputs (the two sonars).
pub const EXTRA: usize = 2;

/// Image planes in the feature vector (grey, inverse depth).
pub const PLANES: usize = 2;

/// Depth at which the inverse-depth plane saturates at 1, m.
pub const Z0: f32 = 0.5;

/// Subtracted from every grey level (centring the grey plane).
pub const GREY_OFFSET: f32 = 0.5;

/// Length of the feature vector for a camera.
pub fn feature_len(cam: &CameraParams) -> usize {
    PLANES * cam.width * cam.height + EXTRA
}

/// The feature vector of `obs`.
pub fn features(obs: &Observation, sonar: &SonarParams) -> Vec<f32> {
    let (gw, gh) = (obs.grey.width, obs.grey.height);
    let mut out = Vec::with_capacity(PLANES * gw * gh + EXTRA);
    out.extend(obs.grey.pixels.iter().map(|g| g - GREY_OFFSET));
    let d = &obs.image;
    for r in 0..gh {
        let dr = (r * d.height) / gh.max(1);
        for c in 0..gw {
            let dc = (c * d.width) / gw.max(1);
            let z = if dr < d.height && dc < d.width {
                d.at(dr, dc)
            } else {
                0.0
            };
            out.push(if z > 0.0 { (Z0 / z).min(1.0) } else { 0.0 });
        }
    }
    for u in obs.sonar {
        out.push((u / sonar.max_range).clamp(0.0, 1.0) as f32);
    }
    out
}
