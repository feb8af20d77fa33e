//! The vector kernels of the layers: the dot product, `y ← y + α x`, and the
//! im2col gather of a `k × k` stride-2 convolution with padding `k / 2`
//! (Chellapilla, Puri & Simard 2006) and its adjoint. Every loop runs in a
//! fixed order, so results are the same bytes for the same inputs.

/// Partial sums of [`dot`] (lanes the compiler vectorises).
const LANES: usize = 8;

/// `Σ_i a_i b_i` over the common length, in [`LANES`] partial sums added in
/// a fixed order.
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
    let (ca, cb) = (a.chunks_exact(LANES), b.chunks_exact(LANES));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    let mut acc = [0.0f32; LANES];
    for (x, y) in ca.zip(cb) {
        for i in 0..LANES {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// `y ← y + α x` over the common length.
pub(super) fn axpy(alpha: f32, x: &[f32], y: &mut [f32]) {
    for (y, &x) in y.iter_mut().zip(x) {
        *y += alpha * x;
    }
}

/// Output size of a `k × k` stride-2 convolution with padding `k / 2` along
/// an input side of `n`: `⌊(n + 2⌊k/2⌋ − k) / 2⌋ + 1`.
pub(super) fn conv_out(n: usize, k: usize) -> usize {
    (n + 2 * (k / 2)).saturating_sub(k) / 2 + 1
}

/// Geometry of a `k × k` stride-2 convolution with padding `k / 2` on a
/// `c_in × h × w` input (channel-major, row-major planes).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct ConvShape {
    /// Input channels.
    pub c_in: usize,
    /// Input height.
    pub h: usize,
    /// Input width.
    pub w: usize,
    /// Kernel side.
    pub k: usize,
    /// Output height.
    pub oh: usize,
    /// Output width.
    pub ow: usize,
}

impl ConvShape {
    /// The geometry for a `c_in × h × w` input and a `k × k` kernel.
    pub fn new(c_in: usize, h: usize, w: usize, k: usize) -> Self {
        let (oh, ow) = (conv_out(h, k), conv_out(w, k));
        Self {
            c_in,
            h,
            w,
            k,
            oh,
            ow,
        }
    }

    /// Input length `c_in · h · w`.
    pub fn in_len(&self) -> usize {
        self.c_in * self.h * self.w
    }

    /// Rows of the im2col matrix (the fan-in `c_in · k²`).
    pub fn rows(&self) -> usize {
        self.c_in * self.k * self.k
    }

    /// Output positions `oh · ow` (the columns of the im2col matrix).
    pub fn positions(&self) -> usize {
        self.oh * self.ow
    }

    /// Input row `2o + t − k/2` for output row/column `o` and kernel offset
    /// `t`, or `None` in the zero padding.
    fn source(&self, o: usize, t: usize, n: usize) -> Option<usize> {
        (2 * o + t).checked_sub(self.k / 2).filter(|&i| i < n)
    }

    /// The output columns `lo..hi` whose input column `2o + t − k/2` lies in
    /// `0..w`, and the input column of `lo` (at most `w`: `lo == hi` then).
    fn valid(&self, t: usize) -> (usize, usize, usize) {
        let pad = self.k / 2;
        let lo = pad.saturating_sub(t).div_ceil(2);
        let hi = (self.w + pad)
            .checked_sub(t + 1)
            .map_or(0, |m| (m / 2 + 1).min(self.ow));
        let lo = lo.min(hi);
        (lo, hi, (2 * lo + t).saturating_sub(pad).min(self.w))
    }
}

/// The im2col matrix of one input `x` (length [`ConvShape::in_len`]):
/// `cols[(c·k + ky)·k + kx][oy·ow + ox] = x[c][2oy + ky − k/2][2ox + kx − k/2]`,
/// 0 in the padding; `cols` holds `rows × positions` values.
pub(super) fn im2col(s: &ConvShape, x: &[f32], cols: &mut [f32]) {
    let p = s.positions();
    for (row, dst) in cols.chunks_exact_mut(p).take(s.rows()).enumerate() {
        let (c, ky, kx) = (row / (s.k * s.k), (row / s.k) % s.k, row % s.k);
        let (lo, hi, start) = s.valid(kx);
        for (oy, line) in dst.chunks_exact_mut(s.ow).enumerate() {
            let Some(iy) = s.source(oy, ky, s.h) else {
                line.fill(0.0);
                continue;
            };
            let src = &x[(c * s.h + iy) * s.w..][..s.w];
            line[..lo].fill(0.0);
            line[hi..].fill(0.0);
            for (d, &v) in line[lo..hi].iter_mut().zip(src[start..].iter().step_by(2)) {
                *d = v;
            }
        }
    }
}

/// The adjoint of [`im2col`]: `dx[c][iy][ix] += Σ dcols[row][pos]` over the
/// entries im2col copied from `x[c][iy][ix]`.
pub(super) fn col2im(s: &ConvShape, dcols: &[f32], dx: &mut [f32]) {
    let p = s.positions();
    for (row, src) in dcols.chunks_exact(p).take(s.rows()).enumerate() {
        let (c, ky, kx) = (row / (s.k * s.k), (row / s.k) % s.k, row % s.k);
        let (lo, hi, start) = s.valid(kx);
        for (oy, line) in src.chunks_exact(s.ow).enumerate() {
            let Some(iy) = s.source(oy, ky, s.h) else {
                continue;
            };
            let dst = &mut dx[(c * s.h + iy) * s.w..][..s.w];
            for (d, &g) in dst[start..].iter_mut().step_by(2).zip(&line[lo..hi]) {
                *d += g;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// im2col entry by entry from its definition.
    fn reference(s: &ConvShape, x: &[f32]) -> Vec<f32> {
        let mut out = Vec::new();
        for row in 0..s.rows() {
            let (c, ky, kx) = (row / (s.k * s.k), (row / s.k) % s.k, row % s.k);
            for oy in 0..s.oh {
                for ox in 0..s.ow {
                    let v = match (s.source(oy, ky, s.h), s.source(ox, kx, s.w)) {
                        (Some(iy), Some(ix)) => x[(c * s.h + iy) * s.w + ix],
                        _ => 0.0,
                    };
                    out.push(v);
                }
            }
        }
        out
    }

    #[test]
    fn im2col_and_its_adjoint_match_the_definition() {
        for (k, h, w) in [
            (5, 32, 32),
            (5, 9, 8),
            (3, 1, 1),
            (3, 2, 3),
            (5, 1, 2),
            (3, 7, 6),
        ] {
            let s = ConvShape::new(2, h, w, k);
            let x: Vec<f32> = (0..s.in_len()).map(|i| i as f32 + 1.0).collect();
            let mut cols = vec![f32::NAN; s.rows() * s.positions()];
            im2col(&s, &x, &mut cols);
            assert_eq!(cols, reference(&s, &x), "k {k}, {h} × {w}");
            // ⟨im2col(x), g⟩ = ⟨x, col2im(g)⟩ for g = im2col(x).
            let mut dx = vec![0.0; s.in_len()];
            col2im(&s, &cols, &mut dx);
            let lhs: f64 = cols.iter().map(|&v| v as f64 * v as f64).sum();
            let rhs: f64 = x.iter().zip(&dx).map(|(&a, &b)| a as f64 * b as f64).sum();
            assert!((lhs - rhs).abs() <= 1e-9 * lhs.max(1.0), "k {k}, {h} × {w}");
        }
    }
}
