//! Vectorised inner loops of the z step: the emission log-densities of a sample
//! under a block of states, the shifted exponentials `exp(ℓ_t(k) − max_k ℓ_t)`, and
//! the scaled backward recursion (`super::messages::backward_scaled`). Each is
//! compiled twice, for baseline x86-64 and for x86-64-v3 (AVX2 + FMA), and chosen
//! at run time ([`Isa::detect`]); no build flag is needed.
//!
//! **Exactness.** The lanes of a vector are states (emissions, exponentials) or
//! rows j of π (the recursion), and every lane performs exactly the floating-point
//! operations, in the same order, of the scalar definitions
//! ([`super::messages::Emission::loglik`], the row sums `Σ_k π_jk b_k` accumulated
//! for k = 0, 1, …, L−1): Rust never contracts `a·b + c` into a fused multiply-add
//! unless asked to (`mul_add`), so the results do not depend on the vector width.
//!
//! **Exponentials.** On the v3 path the exponential is glibc's own algorithm (glibc ≥
//! 2.28, from Arm's optimized-routines: `exp(x) = 2^{k/128} · exp(r)`, a 128-entry
//! table and a degree-5 polynomial; Szabolcs Nagy, 2018), evaluated lane by lane with
//! the fused multiply-adds of glibc's FMA build, which is the one glibc itself runs
//! on a CPU with AVX2 and FMA (its `exp` ifunc); so the values equal `f64::exp`'s
//! bit for bit there (`tests/it/hmm_sweep_paths.rs::vector_exp_is_libm_exp`).
//! Inputs outside the table's range (|x| ≥ 512 with a subnormal result, or
//! |x| ≥ 1024, NaN) go to `f64::exp` itself. The baseline path calls `f64::exp`.

use super::design::Design;

/// States (or rows of π) per vector block.
pub const LANES: usize = 8;

/// One block of lanes.
pub type Lanes = [f64; LANES];

/// The instruction set the kernels run with, detected once per call site.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Isa(Level);

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Level {
    Baseline,
    #[cfg(target_arch = "x86_64")]
    V3,
}

impl Isa {
    /// The best level this CPU supports: x86-64-v3 (AVX2 and FMA) when
    /// `is_x86_feature_detected!` reports both, otherwise baseline. This is the only
    /// constructor of the v3 level, which the dispatch below relies on.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Self(Level::V3);
            }
        }
        Self(Level::Baseline)
    }

    /// The portable level (for comparisons; same values as any other level).
    pub fn baseline() -> Self {
        Self(Level::Baseline)
    }

    /// Whether this is the vector level (AVX2 + FMA).
    pub fn is_v3(self) -> bool {
        self != Self::baseline()
    }
}

/// Emission parameters of all states in blocks of [`LANES`] states (padding states
/// are zero): block b holds A[i, j] at `(b·d + i)·p + j`, the strict lower triangle
/// of L at `(b·d + i)·d + j`, 1 / L[i, i] at `b·d + i`, c at `b`.
#[derive(Debug, Clone, Default)]
pub struct BankBlocks {
    /// Number of states L.
    pub l: usize,
    /// d.
    pub d: usize,
    /// p.
    pub p: usize,
    /// A blocks.
    pub a: Vec<Lanes>,
    /// L blocks (strict lower triangle; the rest is zero).
    pub lsub: Vec<Lanes>,
    /// 1 / diag(L) blocks.
    pub inv_diag: Vec<Lanes>,
    /// c blocks.
    pub log_norm: Vec<Lanes>,
}

impl BankBlocks {
    /// Number of blocks ⌈L / LANES⌉.
    pub fn blocks(&self) -> usize {
        self.l.div_ceil(LANES)
    }
}

/// Store the first `out.len()` (≤ LANES) lanes; a full block is a fixed-size
/// move (a slice copy of unknown length would be a `memmove` call per block).
#[inline(always)]
fn put(out: &mut [f64], v: &Lanes) {
    match out.first_chunk_mut::<LANES>() {
        Some(full) => *full = *v,
        None => {
            for (o, x) in out.iter_mut().zip(v) {
                *o = *x;
            }
        }
    }
}

/// `ℓ(y | x)` under the states of block `b`; `v` holds d blocks of scratch.
#[inline(always)]
fn emission_block(bank: &BankBlocks, b: usize, y: &[f64], x: &[f64], v: &mut [Lanes]) -> Lanes {
    let (d, p) = (bank.d, bank.p);
    let ab = &bank.a[b * d * p..(b + 1) * d * p];
    let lb = &bank.lsub[b * d * d..(b + 1) * d * d];
    let ib = &bank.inv_diag[b * d..(b + 1) * d];
    let mut quad = [0.0; LANES];
    let rows = ab.chunks_exact(p.max(1)).zip(lb.chunks_exact(d.max(1)));
    for (i, ((arow, lrow), inv)) in rows.zip(ib).enumerate() {
        let mut r = [y[i]; LANES];
        for (a, &xj) in arow.iter().zip(x) {
            for q in 0..LANES {
                r[q] -= a[q] * xj;
            }
        }
        for (lk, vj) in lrow[..i].iter().zip(&v[..i]) {
            for q in 0..LANES {
                r[q] -= lk[q] * vj[q];
            }
        }
        let mut vi = [0.0; LANES];
        for q in 0..LANES {
            vi[q] = r[q] * inv[q];
            quad[q] += vi[q] * vi[q];
        }
        v[i] = vi;
    }
    let c = &bank.log_norm[b];
    let mut out = [0.0; LANES];
    for q in 0..LANES {
        out[q] = c[q] - 0.5 * quad[q];
    }
    out
}

#[inline(always)]
fn emissions_generic(bank: &BankBlocks, design: &Design, ll: &mut [f64], v: &mut [Lanes]) {
    let l = bank.l.max(1);
    for (t, out) in ll.chunks_exact_mut(l).enumerate() {
        let (y, x) = (design.y(t), design.x(t));
        for (b, chunk) in out.chunks_mut(LANES).enumerate() {
            let vals = emission_block(bank, b, y, x, v);
            put(chunk, &vals);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn emissions_v3(bank: &BankBlocks, design: &Design, ll: &mut [f64], v: &mut [Lanes]) {
    emissions_generic(bank, design, ll, v)
}

/// Fill `ll` (n×L, already sized) with `ℓ_t(k)`; `v` holds d blocks of scratch.
pub fn emissions(isa: Isa, bank: &BankBlocks, design: &Design, ll: &mut [f64], v: &mut [Lanes]) {
    match isa.0 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::V3` is only constructed by `Isa::detect` after
        // `is_x86_feature_detected!` confirmed AVX2 and FMA on this CPU, the only
        // requirement of calling a `#[target_feature(enable = "avx2,fma")]` function.
        Level::V3 => unsafe { emissions_v3(bank, design, ll, v) },
        Level::Baseline => emissions_generic(bank, design, ll, v),
    }
}

#[inline(always)]
fn shifted_exp_generic<const V3: bool>(
    ll: &[f64],
    l: usize,
    e: &mut [f64],
    mx: &mut [f64],
) -> bool {
    let l = l.max(1);
    let rows = ll.chunks_exact(l).zip(e.chunks_exact_mut(l));
    for ((row, erow), m) in rows.zip(mx.iter_mut()) {
        let mrow = row.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !mrow.is_finite() {
            return false;
        }
        *m = mrow;
        for (ec, lc) in erow.chunks_mut(LANES).zip(row.chunks(LANES)) {
            let mut xs = [0.0; LANES];
            for (x, v) in xs.iter_mut().zip(lc) {
                *x = v - mrow;
            }
            let ys = if V3 { exp_lanes(&xs) } else { xs.map(f64::exp) };
            put(ec, &ys);
        }
    }
    true
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn shifted_exp_v3(ll: &[f64], l: usize, e: &mut [f64], mx: &mut [f64]) -> bool {
    shifted_exp_generic::<true>(ll, l, e, mx)
}

/// For every row t of `ll` (n×L): `mx[t] = max_k ℓ_t(k)` and
/// `e[t, k] = exp(ℓ_t(k) − mx[t])`. False (and `e` partly filled) if a row's
/// maximum is not finite.
pub fn shifted_exp(isa: Isa, ll: &[f64], l: usize, e: &mut [f64], mx: &mut [f64]) -> bool {
    match isa.0 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `emissions`: V3 implies AVX2 and FMA were detected.
        Level::V3 => unsafe { shifted_exp_v3(ll, l, e, mx) },
        Level::Baseline => shifted_exp_generic::<false>(ll, l, e, mx),
    }
}

/// Blocks of rows whose sums one pass over k accumulates together: independent
/// chains of additions, so that the adds of one block do not wait for the
/// previous add of the same block (6 vector accumulators at 4 lanes each).
const ROW_GROUP: usize = 3;

/// `acc_i[q] = Σ_k blk_i[k][q] · b_k` for the `G` blocks of πᵀ starting at block
/// `first`, each sum over k = 0, 1, …, L−1 in that order (the scalar order).
#[inline(always)]
fn row_sums<const G: usize>(pi_blocks: &[Lanes], l: usize, first: usize, b: &[f64]) -> [Lanes; G] {
    let blocks: [&[Lanes]; G] = std::array::from_fn(|i| {
        let start = (first + i) * l;
        &pi_blocks[start..start + l]
    });
    let mut acc = [[0.0; LANES]; G];
    for (k, &bk) in b.iter().enumerate() {
        for (a, blk) in acc.iter_mut().zip(&blocks) {
            let pk = &blk[k];
            for q in 0..LANES {
                a[q] += pk[q] * bk;
            }
        }
    }
    acc
}

/// One scaled backward step: `b_k = e_k·next_k`, `s_j = Σ_k π_jk b_k` (k ascending),
/// `cur_j = s_j · (1 / c)` with `c = max_j s_j`; returns c. The blocks of rows are
/// summed [`ROW_GROUP`] at a time, each in the scalar order, so the values do not
/// depend on the grouping. The maximum is taken lane by lane (`s > m` keeps m for
/// a NaN s, as `f64::max` does; every s_j ≥ +0 and the padding rows sum to +0 or
/// NaN, so they never change c).
#[inline(always)]
fn scaled_step(
    pi_blocks: &[Lanes],
    et: &[f64],
    next: &[f64],
    cur: &mut [f64],
    b: &mut [f64],
) -> f64 {
    let l = et.len().max(1);
    for ((bk, ek), nk) in b.iter_mut().zip(et).zip(next) {
        *bk = ek * nk;
    }
    let nb = l.div_ceil(LANES);
    let mut m = [0.0f64; LANES];
    let mut keep = |acc: &Lanes, block: usize, cur: &mut [f64]| {
        let out = &mut cur[block * LANES..((block + 1) * LANES).min(l)];
        put(out, acc);
        for q in 0..LANES {
            m[q] = if acc[q] > m[q] { acc[q] } else { m[q] };
        }
    };
    let mut block = 0;
    while block + ROW_GROUP <= nb {
        let sums = row_sums::<ROW_GROUP>(pi_blocks, l, block, b);
        for (i, acc) in sums.iter().enumerate() {
            keep(acc, block + i, cur);
        }
        block += ROW_GROUP;
    }
    while block < nb {
        let [acc] = row_sums::<1>(pi_blocks, l, block, b);
        keep(&acc, block, cur);
        block += 1;
    }
    let c = m.iter().fold(0.0f64, |c, &v| if v > c { v } else { c });
    let inv = 1.0 / c;
    for cj in cur.iter_mut() {
        *cj *= inv;
    }
    c
}

#[inline(always)]
fn recursion_generic(
    pi_blocks: &[Lanes],
    l: usize,
    e: &[f64],
    mx: &[f64],
    msg: &mut [f64],
    b: &mut [f64],
) -> Option<f64> {
    let mut log_scale = 0.0;
    for t in (0..mx.len()).rev() {
        log_scale += mx[t];
        if t == 0 {
            break;
        }
        let (head, tail) = msg.split_at_mut((t + 1) * l);
        let (et, cur) = (&e[t * l..(t + 1) * l], &mut head[t * l..(t + 1) * l]);
        let c = scaled_step(pi_blocks, et, &tail[..l], cur, b);
        if !(c > 0.0 && c.is_finite()) {
            return None;
        }
        log_scale += c.ln();
    }
    Some(log_scale)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn recursion_v3(
    pi_blocks: &[Lanes],
    l: usize,
    e: &[f64],
    mx: &[f64],
    msg: &mut [f64],
    b: &mut [f64],
) -> Option<f64> {
    recursion_generic(pi_blocks, l, e, mx, msg, b)
}

/// The scaled backward recursion over t = n−1, …, 1 (n = `mx.len()`): fills rows
/// 1..n of `msg` ((n+1)×L, row n already 1) from the shifted exponentials `e` and
/// returns `Σ_t mx_t + Σ_{t ≥ 1} log c_t` accumulated in that order, or None if a
/// step's sums are all zero (or not finite). `pi_blocks` as in
/// `Transitions::pi_blocks`; `b` holds L values of scratch.
pub fn scaled_recursion(
    isa: Isa,
    pi_blocks: &[Lanes],
    l: usize,
    e: &[f64],
    mx: &[f64],
    msg: &mut [f64],
    b: &mut [f64],
) -> Option<f64> {
    match isa.0 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `emissions`: V3 implies AVX2 and FMA were detected.
        Level::V3 => unsafe { recursion_v3(pi_blocks, l, e, mx, msg, b) },
        Level::Baseline => recursion_generic(pi_blocks, l, e, mx, msg, b),
    }
}

/// `exp` of each lane (see the module documentation).
pub fn exp(isa: Isa, x: &Lanes) -> Lanes {
    match isa.0 {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `emissions`: V3 implies AVX2 and FMA were detected.
        Level::V3 => unsafe { exp_v3(x) },
        Level::Baseline => x.map(f64::exp),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn exp_v3(x: &Lanes) -> Lanes {
    exp_lanes(x)
}

const INV_LN2_N: f64 = f64::from_bits(0x40671547652b82fe);
const NEG_LN2_HI_N: f64 = f64::from_bits(0xbf762e42fefa0000);
const NEG_LN2_LO_N: f64 = f64::from_bits(0xbd0cf79abc9e3b3a);
const C2: f64 = f64::from_bits(0x3fdffffffffffdbd);
const C3: f64 = f64::from_bits(0x3fc555555555543c);
const C4: f64 = f64::from_bits(0x3fa55555cf172b91);
const C5: f64 = f64::from_bits(0x3f81111167a4d017);
const SHIFT: f64 = f64::from_bits(0x4338000000000000);

/// glibc's `exp` with the fused operations of its FMA build, lane by lane: the
/// main path for 2⁻⁵⁴ ≤ |x| < 512, `1 + x` below, the rescaled path for
/// −1024 < x ≤ −512 with a normal result, `f64::exp` for everything else.
#[inline(always)]
fn exp_lanes(x: &Lanes) -> Lanes {
    let mut out = [0.0; LANES];
    let mut rest = false;
    for q in 0..LANES {
        let xq = x[q];
        let abstop = (xq.to_bits() >> 52) & 0x7ff;
        let kd = xq.mul_add(INV_LN2_N, SHIFT);
        let ki = kd.to_bits();
        let kd = kd - SHIFT;
        let r = kd.mul_add(NEG_LN2_HI_N, xq);
        let r = kd.mul_add(NEG_LN2_LO_N, r);
        let idx = 2 * (ki & 0x7f) as usize;
        let tail = f64::from_bits(EXP_TAB[idx]);
        let sbits = EXP_TAB[idx + 1].wrapping_add(ki << 45);
        let r2 = r * r;
        let p23 = r.mul_add(C3, C2);
        let p45 = r.mul_add(C5, C4);
        let tmp = p23.mul_add(r2, r + tail);
        let tmp = (r2 * r2).mul_add(p45, tmp);
        let main = f64::from_bits(sbits);
        let main = main.mul_add(tmp, main);
        // −1024 < x ≤ −512: glibc's `specialcase` for k < 0 (scale by 2^1022
        // first; its product and sum are not fused).
        let low = f64::from_bits(sbits.wrapping_add(1022 << 52));
        let low = low + low * tmp;
        let (mid, negative) = (abstop == 0x408, xq < 0.0);
        out[q] = if abstop < 0x3c9 {
            1.0 + xq
        } else if mid {
            low * f64::from_bits(0x0010_0000_0000_0000)
        } else if abstop > 0x408 {
            // x ≤ −1024 (−∞ included) underflows to +0.
            0.0
        } else {
            main
        };
        rest |= (mid && !(negative && low >= 1.0)) || (abstop > 0x408 && !negative);
    }
    if rest {
        for (o, &xq) in out.iter_mut().zip(x) {
            let abstop = (xq.to_bits() >> 52) & 0x7ff;
            if abstop >= 0x408 {
                *o = xq.exp();
            }
        }
    }
    out
}

/// glibc's `__exp_data.tab`: for i < 128, `tab[2i]` is the tail and
/// `tab[2i + 1] + (i << 45)` the bits of the scale of `2^{i/128}`.
#[rustfmt::skip]
static EXP_TAB: [u64; 256] = [
    0x0000000000000000, 0x3ff0000000000000, 0x3c9b3b4f1a88bf6e, 0x3feff63da9fb3335,
    0xbc7160139cd8dc5d, 0x3fefec9a3e778061, 0xbc905e7a108766d1, 0x3fefe315e86e7f85,
    0x3c8cd2523567f613, 0x3fefd9b0d3158574, 0xbc8bce8023f98efa, 0x3fefd06b29ddf6de,
    0x3c60f74e61e6c861, 0x3fefc74518759bc8, 0x3c90a3e45b33d399, 0x3fefbe3ecac6f383,
    0x3c979aa65d837b6d, 0x3fefb5586cf9890f, 0x3c8eb51a92fdeffc, 0x3fefac922b7247f7,
    0x3c3ebe3d702f9cd1, 0x3fefa3ec32d3d1a2, 0xbc6a033489906e0b, 0x3fef9b66affed31b,
    0xbc9556522a2fbd0e, 0x3fef9301d0125b51, 0xbc5080ef8c4eea55, 0x3fef8abdc06c31cc,
    0xbc91c923b9d5f416, 0x3fef829aaea92de0, 0x3c80d3e3e95c55af, 0x3fef7a98c8a58e51,
    0xbc801b15eaa59348, 0x3fef72b83c7d517b, 0xbc8f1ff055de323d, 0x3fef6af9388c8dea,
    0x3c8b898c3f1353bf, 0x3fef635beb6fcb75, 0xbc96d99c7611eb26, 0x3fef5be084045cd4,
    0x3c9aecf73e3a2f60, 0x3fef54873168b9aa, 0xbc8fe782cb86389d, 0x3fef4d5022fcd91d,
    0x3c8a6f4144a6c38d, 0x3fef463b88628cd6, 0x3c807a05b0e4047d, 0x3fef3f49917ddc96,
    0x3c968efde3a8a894, 0x3fef387a6e756238, 0x3c875e18f274487d, 0x3fef31ce4fb2a63f,
    0x3c80472b981fe7f2, 0x3fef2b4565e27cdd, 0xbc96b87b3f71085e, 0x3fef24dfe1f56381,
    0x3c82f7e16d09ab31, 0x3fef1e9df51fdee1, 0xbc3d219b1a6fbffa, 0x3fef187fd0dad990,
    0x3c8b3782720c0ab4, 0x3fef1285a6e4030b, 0x3c6e149289cecb8f, 0x3fef0cafa93e2f56,
    0x3c834d754db0abb6, 0x3fef06fe0a31b715, 0x3c864201e2ac744c, 0x3fef0170fc4cd831,
    0x3c8fdd395dd3f84a, 0x3feefc08b26416ff, 0xbc86a3803b8e5b04, 0x3feef6c55f929ff1,
    0xbc924aedcc4b5068, 0x3feef1a7373aa9cb, 0xbc9907f81b512d8e, 0x3feeecae6d05d866,
    0xbc71d1e83e9436d2, 0x3feee7db34e59ff7, 0xbc991919b3ce1b15, 0x3feee32dc313a8e5,
    0x3c859f48a72a4c6d, 0x3feedea64c123422, 0xbc9312607a28698a, 0x3feeda4504ac801c,
    0xbc58a78f4817895b, 0x3feed60a21f72e2a, 0xbc7c2c9b67499a1b, 0x3feed1f5d950a897,
    0x3c4363ed60c2ac11, 0x3feece086061892d, 0x3c9666093b0664ef, 0x3feeca41ed1d0057,
    0x3c6ecce1daa10379, 0x3feec6a2b5c13cd0, 0x3c93ff8e3f0f1230, 0x3feec32af0d7d3de,
    0x3c7690cebb7aafb0, 0x3feebfdad5362a27, 0x3c931dbdeb54e077, 0x3feebcb299fddd0d,
    0xbc8f94340071a38e, 0x3feeb9b2769d2ca7, 0xbc87deccdc93a349, 0x3feeb6daa2cf6642,
    0xbc78dec6bd0f385f, 0x3feeb42b569d4f82, 0xbc861246ec7b5cf6, 0x3feeb1a4ca5d920f,
    0x3c93350518fdd78e, 0x3feeaf4736b527da, 0x3c7b98b72f8a9b05, 0x3feead12d497c7fd,
    0x3c9063e1e21c5409, 0x3feeab07dd485429, 0x3c34c7855019c6ea, 0x3feea9268a5946b7,
    0x3c9432e62b64c035, 0x3feea76f15ad2148, 0xbc8ce44a6199769f, 0x3feea5e1b976dc09,
    0xbc8c33c53bef4da8, 0x3feea47eb03a5585, 0xbc845378892be9ae, 0x3feea34634ccc320,
    0xbc93cedd78565858, 0x3feea23882552225, 0x3c5710aa807e1964, 0x3feea155d44ca973,
    0xbc93b3efbf5e2228, 0x3feea09e667f3bcd, 0xbc6a12ad8734b982, 0x3feea012750bdabf,
    0xbc6367efb86da9ee, 0x3fee9fb23c651a2f, 0xbc80dc3d54e08851, 0x3fee9f7df9519484,
    0xbc781f647e5a3ecf, 0x3fee9f75e8ec5f74, 0xbc86ee4ac08b7db0, 0x3fee9f9a48a58174,
    0xbc8619321e55e68a, 0x3fee9feb564267c9, 0x3c909ccb5e09d4d3, 0x3feea0694fde5d3f,
    0xbc7b32dcb94da51d, 0x3feea11473eb0187, 0x3c94ecfd5467c06b, 0x3feea1ed0130c132,
    0x3c65ebe1abd66c55, 0x3feea2f336cf4e62, 0xbc88a1c52fb3cf42, 0x3feea427543e1a12,
    0xbc9369b6f13b3734, 0x3feea589994cce13, 0xbc805e843a19ff1e, 0x3feea71a4623c7ad,
    0xbc94d450d872576e, 0x3feea8d99b4492ed, 0x3c90ad675b0e8a00, 0x3feeaac7d98a6699,
    0x3c8db72fc1f0eab4, 0x3feeace5422aa0db, 0xbc65b6609cc5e7ff, 0x3feeaf3216b5448c,
    0x3c7bf68359f35f44, 0x3feeb1ae99157736, 0xbc93091fa71e3d83, 0x3feeb45b0b91ffc6,
    0xbc5da9b88b6c1e29, 0x3feeb737b0cdc5e5, 0xbc6c23f97c90b959, 0x3feeba44cbc8520f,
    0xbc92434322f4f9aa, 0x3feebd829fde4e50, 0xbc85ca6cd7668e4b, 0x3feec0f170ca07ba,
    0x3c71affc2b91ce27, 0x3feec49182a3f090, 0x3c6dd235e10a73bb, 0x3feec86319e32323,
    0xbc87c50422622263, 0x3feecc667b5de565, 0x3c8b1c86e3e231d5, 0x3feed09bec4a2d33,
    0xbc91bbd1d3bcbb15, 0x3feed503b23e255d, 0x3c90cc319cee31d2, 0x3feed99e1330b358,
    0x3c8469846e735ab3, 0x3feede6b5579fdbf, 0xbc82dfcd978e9db4, 0x3feee36bbfd3f37a,
    0x3c8c1a7792cb3387, 0x3feee89f995ad3ad, 0xbc907b8f4ad1d9fa, 0x3feeee07298db666,
    0xbc55c3d956dcaeba, 0x3feef3a2b84f15fb, 0xbc90a40e3da6f640, 0x3feef9728de5593a,
    0xbc68d6f438ad9334, 0x3feeff76f2fb5e47, 0xbc91eee26b588a35, 0x3fef05b030a1064a,
    0x3c74ffd70a5fddcd, 0x3fef0c1e904bc1d2, 0xbc91bdfbfa9298ac, 0x3fef12c25bd71e09,
    0x3c736eae30af0cb3, 0x3fef199bdd85529c, 0x3c8ee3325c9ffd94, 0x3fef20ab5fffd07a,
    0x3c84e08fd10959ac, 0x3fef27f12e57d14b, 0x3c63cdaf384e1a67, 0x3fef2f6d9406e7b5,
    0x3c676b2c6c921968, 0x3fef3720dcef9069, 0xbc808a1883ccb5d2, 0x3fef3f0b555dc3fa,
    0xbc8fad5d3ffffa6f, 0x3fef472d4a07897c, 0xbc900dae3875a949, 0x3fef4f87080d89f2,
    0x3c74a385a63d07a7, 0x3fef5818dcfba487, 0xbc82919e2040220f, 0x3fef60e316c98398,
    0x3c8e5a50d5c192ac, 0x3fef69e603db3285, 0x3c843a59ac016b4b, 0x3fef7321f301b460,
    0xbc82d52107b43e1f, 0x3fef7c97337b9b5f, 0xbc892ab93b470dc9, 0x3fef864614f5a129,
    0x3c74b604603a88d3, 0x3fef902ee78b3ff6, 0x3c83c5ec519d7271, 0x3fef9a51fbc74c83,
    0xbc8ff7128fd391f0, 0x3fefa4afa2a490da, 0xbc8dae98e223747d, 0x3fefaf482d8e67f1,
    0x3c8ec3bc41aa2008, 0x3fefba1bee615a27, 0x3c842b94c3a9eb32, 0x3fefc52b376bba97,
    0x3c8a64a931d185ee, 0x3fefd0765b6e4540, 0xbc8e37bae43be3ed, 0x3fefdbfdad9cbe14,
    0x3c77893b4d91cd9d, 0x3fefe7c1819e90d8, 0x3c5305c14160cc89, 0x3feff3c22b8f71f1,
];
