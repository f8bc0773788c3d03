//! Covariance propagation `P <- Phi P Phi^T + Qd` for the per-sample path.
//!
//! `F` is block sparse (17 of 49 3x3 blocks are structurally non-zero for 21 states), and so is
//! `Phi = I + F dt + (F dt)^2 / 2`. [`CovPropagator`] multiplies only the non-zero blocks, and
//! folds the trapezoidal `Qd = (Phi Qc Phi^T + Qc) dt / 2` into the product as
//! `P <- Phi (P + Qc dt/2) Phi^T + Qc dt/2`, which costs no extra matrix product. No allocation.

use nalgebra::{SMatrix, SVector};

use super::layout::{ATT, BA, BG, POS, SA, SG, VEL};

/// Number of 3x3 blocks per side for the largest model.
const MAX_BLOCKS: usize = 7;

/// Which 3x3 blocks of a matrix may be non-zero: `mask[i][j]` for block row `i`, column `j`.
pub type BlockMask = [[bool; MAX_BLOCKS]; MAX_BLOCKS];

/// The structural non-zero blocks of `F` (see [`super::model`]) for `n` states.
pub fn f_structure(n: usize) -> BlockMask {
    let b = |slot: usize| slot / 3;
    let mut m = [[false; MAX_BLOCKS]; MAX_BLOCKS];
    let mut set = |r: usize, c: usize| m[b(r)][b(c)] = true;
    set(POS, POS);
    set(POS, VEL);
    for c in [POS, VEL, ATT, BA] {
        set(VEL, c);
    }
    for c in [POS, VEL, ATT, BG] {
        set(ATT, c);
    }
    set(BA, BA);
    set(BG, BG);
    if n == 21 {
        set(VEL, SA);
        set(ATT, SG);
    }
    m
}

fn transpose_mask(m: &BlockMask, nb: usize) -> BlockMask {
    let mut t = [[false; MAX_BLOCKS]; MAX_BLOCKS];
    for i in 0..nb {
        for j in 0..nb {
            t[j][i] = m[i][j];
        }
    }
    t
}

fn mask_product(a: &BlockMask, b: &BlockMask, nb: usize) -> BlockMask {
    let mut m = [[false; MAX_BLOCKS]; MAX_BLOCKS];
    for i in 0..nb {
        for j in 0..nb {
            m[i][j] = (0..nb).any(|k| a[i][k] && b[k][j]);
        }
    }
    m
}

/// The structurally non-zero elements of a block-sparse matrix, row by row: for row `i`, the
/// columns `cols[start[i]..start[i + 1]]`. A fixed list avoids data-dependent branches.
#[derive(Debug, Clone)]
struct RowPattern {
    start: Vec<usize>,
    cols: Vec<usize>,
}

impl RowPattern {
    fn new(mask: &BlockMask, n: usize) -> Self {
        Self::from_fn(n, |i, k| mask[i / 3][k / 3])
    }

    fn from_fn(n: usize, keep: impl Fn(usize, usize) -> bool) -> Self {
        let mut start = vec![0];
        let mut cols = Vec::new();
        for i in 0..n {
            cols.extend((0..n).filter(|&k| keep(i, k)));
            start.push(cols.len());
        }
        Self { start, cols }
    }
}

/// `out = B A^T`: column `i` of the result is `sum_k A[i][k] B[:, k]` over the pattern of `A`.
/// For symmetric `B` this is `(A B)^T`. Each output column is accumulated in a local array
/// (registers) from contiguous columns of `B` and stored once. `FUSED` accumulates with
/// fused multiply-adds (only where the CPU has them: elsewhere `mul_add` is a library call).
#[inline(always)]
fn mul_transposed_generic<const N: usize, const FUSED: bool>(
    a: &SMatrix<f64, N, N>,
    pat: &RowPattern,
    b: &SMatrix<f64, N, N>,
    out: &mut SMatrix<f64, N, N>,
) {
    let a = a.as_slice();
    let b = b.as_slice();
    let out = out.as_mut_slice();
    for i in 0..N {
        let mut acc = [0.0f64; N];
        for &k in &pat.cols[pat.start[i]..pat.start[i + 1]] {
            let a_ik = a[k * N + i];
            let src: &[f64; N] = b[k * N..k * N + N].try_into().expect("N elements");
            for r in 0..N {
                acc[r] = madd::<FUSED>(a_ik, src[r], acc[r]);
            }
        }
        out[i * N..i * N + N].copy_from_slice(&acc);
    }
}

/// The first `L` rows of column `i` of `B A^T` (as [`mul_transposed_generic`]) into `out`.
#[inline(always)]
fn column_prefix<const N: usize, const L: usize, const FUSED: bool>(
    a: &[f64],
    pat: &RowPattern,
    b: &[f64],
    out: &mut [f64],
    i: usize,
) {
    let mut acc = [0.0f64; L];
    for &k in &pat.cols[pat.start[i]..pat.start[i + 1]] {
        let a_ik = a[k * N + i];
        let src: &[f64; L] = b[k * N..k * N + L].try_into().expect("L elements");
        for r in 0..L {
            acc[r] = madd::<FUSED>(a_ik, src[r], acc[r]);
        }
    }
    out[i * N..i * N + L].copy_from_slice(&acc);
}

/// `out = B A^T` on and above the diagonal (rows `0..=i` of column `i`, rounded up to a
/// multiple of four rows so that every column is a fixed-length loop; the rows below are
/// left as they are). Each element computed is summed in the same order as by
/// [`mul_transposed_generic`].
#[inline(always)]
fn mul_transposed_upper_generic<const N: usize, const FUSED: bool>(
    a: &SMatrix<f64, N, N>,
    pat: &RowPattern,
    b: &SMatrix<f64, N, N>,
    out: &mut SMatrix<f64, N, N>,
) {
    let (a, b, out) = (a.as_slice(), b.as_slice(), out.as_mut_slice());
    for i in 0..N {
        match (i / 4 * 4 + 4).min(N) {
            4 => column_prefix::<N, 4, FUSED>(a, pat, b, out, i),
            8 => column_prefix::<N, 8, FUSED>(a, pat, b, out, i),
            12 => column_prefix::<N, 12, FUSED>(a, pat, b, out, i),
            16 if N >= 16 => column_prefix::<N, 16, FUSED>(a, pat, b, out, i),
            20 if N >= 20 => column_prefix::<N, 20, FUSED>(a, pat, b, out, i),
            _ => column_prefix::<N, N, FUSED>(a, pat, b, out, i),
        }
    }
}

/// `a * b + c`, fused (one rounding) or not.
#[inline(always)]
fn madd<const FUSED: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FUSED { a.mul_add(b, c) } else { c + a * b }
}

/// The products, compiled for AVX2 and FMA as well as for the baseline, chosen at run time:
/// the crate is built for generic x86-64 (SSE2), where these loops reach half the machine's
/// throughput.
macro_rules! dispatch {
    ($name:ident, $generic:ident, $avx:ident) => {
        #[inline]
        fn $name<const N: usize>(
            a: &SMatrix<f64, N, N>,
            pat: &RowPattern,
            b: &SMatrix<f64, N, N>,
            out: &mut SMatrix<f64, N, N>,
        ) {
            #[cfg(target_arch = "x86_64")]
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only
                // requirement of a `target_feature` function.
                unsafe { $avx(a, pat, b, out) };
                return;
            }
            $generic::<N, false>(a, pat, b, out)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn $avx<const N: usize>(
            a: &SMatrix<f64, N, N>,
            pat: &RowPattern,
            b: &SMatrix<f64, N, N>,
            out: &mut SMatrix<f64, N, N>,
        ) {
            $generic::<N, true>(a, pat, b, out)
        }
    };
}

dispatch!(mul_transposed, mul_transposed_generic, mul_transposed_avx2);
dispatch!(
    mul_transposed_upper,
    mul_transposed_upper_generic,
    mul_transposed_upper_avx2
);

/// `A v` for a dense `A`, column by column into a local accumulator (at this size the dense
/// product, vectorised, costs fewer instructions than walking a sparse pattern).
#[inline(always)]
fn mat_vec_generic<const N: usize, const FUSED: bool>(
    a: &SMatrix<f64, N, N>,
    v: &SVector<f64, N>,
) -> SVector<f64, N> {
    let a = a.as_slice();
    let mut acc = [0.0f64; N];
    for j in 0..N {
        let vj = v[j];
        let col: &[f64; N] = a[j * N..j * N + N].try_into().expect("N elements");
        for r in 0..N {
            acc[r] = madd::<FUSED>(col[r], vj, acc[r]);
        }
    }
    SVector::from(acc)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn mat_vec_avx2<const N: usize>(
    a: &SMatrix<f64, N, N>,
    v: &SVector<f64, N>,
) -> SVector<f64, N> {
    mat_vec_generic::<N, true>(a, v)
}

/// `A v`, with AVX2 and FMA when the CPU has them (as the covariance products).
#[inline]
pub fn mat_vec<const N: usize>(a: &SMatrix<f64, N, N>, v: &SVector<f64, N>) -> SVector<f64, N> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only requirement
        // of a `target_feature` function.
        return unsafe { mat_vec_avx2(a, v) };
    }
    mat_vec_generic::<N, false>(a, v)
}

/// Propagates the error covariance over one step with the second-order series transition
/// matrix, multiplying only structurally non-zero blocks.
///
/// Construction allocates the two position lists; stepping does not allocate.
#[derive(Debug, Clone)]
pub struct CovPropagator<const N: usize> {
    f_mask: BlockMask,
    f_t_pat: RowPattern,
    phi_pat: RowPattern,
    phi: SMatrix<f64, N, N>,
    tmp: SMatrix<f64, N, N>,
}

impl<const N: usize> Default for CovPropagator<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> CovPropagator<N> {
    /// A propagator for the `N`-state model.
    pub fn new() -> Self {
        let nb = N / 3;
        let f_mask = f_structure(N);
        let f2 = mask_product(&f_mask, &f_mask, nb);
        let mut phi_mask = [[false; MAX_BLOCKS]; MAX_BLOCKS];
        for i in 0..nb {
            for j in 0..nb {
                phi_mask[i][j] = i == j || f_mask[i][j] || f2[i][j];
            }
        }
        Self {
            f_mask,
            f_t_pat: RowPattern::new(&transpose_mask(&f_mask, nb), N),
            phi_pat: RowPattern::new(&phi_mask, N),
            phi: SMatrix::zeros(),
            tmp: SMatrix::zeros(),
        }
    }

    /// A propagator that skips, besides the zero blocks, the elements that are structurally
    /// zero inside them for this model (found by evaluating `F` at a generic point, plus the
    /// whole diagonal). Faster than [`Self::new`] by the share of those elements.
    pub fn for_model(model: &crate::errstate::ErrorModel<N>) -> Self {
        use crate::errstate::Linearization;
        use nalgebra::{UnitQuaternion, Vector3};
        let generic = Linearization {
            pos: crate::earth::Geodetic {
                lat: 0.6123,
                lon: 0.3,
                h: 123.4,
            },
            v_n: Vector3::new(7.1, -3.3, 0.27),
            c_b_n: UnitQuaternion::from_euler_angles(0.11, -0.07, 1.3)
                .to_rotation_matrix()
                .into_inner(),
            f_b: Vector3::new(0.31, -0.22, -9.7),
            w_ib_b: Vector3::new(0.013, -0.021, 0.17),
        };
        let f = model.f(&generic);
        let nz = |m: &SMatrix<f64, N, N>, i: usize, k: usize| i == k || m[(i, k)] != 0.0;
        let mut base = Self::new();
        // Boolean structure of F and of Phi = I + F + F^2 at element level, within the blocks.
        let fs = SMatrix::<f64, N, N>::from_fn(|i, k| if nz(&f, i, k) { 1.0 } else { 0.0 });
        let phi_s = fs + fs * fs;
        base.f_t_pat = RowPattern::from_fn(N, |i, k| nz(&fs, k, i) && base.f_mask[k / 3][i / 3]);
        base.phi_pat = RowPattern::from_fn(N, |i, k| nz(&phi_s, i, k));
        base
    }

    /// The structural mask of `F` this propagator assumes.
    pub fn f_mask(&self) -> &BlockMask {
        &self.f_mask
    }

    /// The transition matrix of the last call to [`Self::propagate`].
    pub fn phi(&self) -> &SMatrix<f64, N, N> {
        &self.phi
    }

    /// `Phi = I + F dt + (F dt)^2 / 2` into `self.phi`.
    ///
    /// Uses the structure of the model: the rows of the sensor-error states (9 onwards) hold
    /// only their diagonal, so `F^2` has navigation rows `sum_k F[0..9, k] F[k][j]` and the
    /// diagonal `F[i][i]^2` below. With fused multiply-adds where the CPU has AVX2 and FMA.
    #[inline]
    pub fn transition(&mut self, f: &SMatrix<f64, N, N>, dt: f64) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above), the only
            // requirement of a `target_feature` function.
            unsafe { self.transition_avx2(f, dt) };
            return;
        }
        self.transition_generic::<false>(f, dt)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn transition_avx2(&mut self, f: &SMatrix<f64, N, N>, dt: f64) {
        self.transition_generic::<true>(f, dt)
    }

    #[inline(always)]
    fn transition_generic<const FUSED: bool>(&mut self, f: &SMatrix<f64, N, N>, dt: f64) {
        const NAV: usize = 9;
        let fs = f.as_slice();
        let f2 = self.tmp.as_mut_slice();
        f2.fill(0.0);
        for j in 0..N {
            // Column j of F^2 (navigation rows): sum over the non-zero F[k][j].
            let mut acc = [0.0f64; NAV];
            for &k in &self.f_t_pat.cols[self.f_t_pat.start[j]..self.f_t_pat.start[j + 1]] {
                let f_kj = fs[j * N + k];
                let col: &[f64; NAV] = fs[k * N..k * N + NAV].try_into().expect("9 rows");
                for r in 0..NAV {
                    acc[r] = madd::<FUSED>(f_kj, col[r], acc[r]);
                }
            }
            f2[j * N..j * N + NAV].copy_from_slice(&acc);
        }
        for i in NAV..N {
            f2[i * N + i] = fs[i * N + i] * fs[i * N + i];
        }
        let half_dt2 = 0.5 * dt * dt;
        for ((p, f), f2) in self.phi.as_mut_slice().iter_mut().zip(fs).zip(f2.iter()) {
            *p = madd::<FUSED>(*f2, half_dt2, *f * dt);
        }
        for i in 0..N {
            self.phi[(i, i)] += 1.0;
        }
    }

    /// Sets the transition matrix the next [`Self::propagate_with_last_phi`] uses (e.g. the
    /// product of the transitions of consecutive steps). Elements outside the transition's
    /// structure (third and higher powers of `F`, beyond the series' order) are not used.
    pub fn set_phi(&mut self, phi: &SMatrix<f64, N, N>) {
        self.phi = *phi;
    }

    /// Propagates another covariance over the same step with the transition matrix of the
    /// last [`Self::propagate`] or [`Self::transition`] (same `qc` and `dt`).
    #[inline]
    pub fn propagate_with_last_phi(
        &mut self,
        p: &mut SMatrix<f64, N, N>,
        qc: &SMatrix<f64, N, N>,
        dt: f64,
    ) {
        let half_dt = 0.5 * dt;
        add_block_diagonal(p, qc, half_dt);
        mul_transposed(&self.phi, &self.phi_pat, p, &mut self.tmp);
        self.tmp.transpose_mut();
        // Only the upper triangle (in columns of fixed lengths, multiples of four rows) is
        // computed; it is then mirrored.
        mul_transposed_upper(&self.phi, &self.phi_pat, &self.tmp, p);
        add_block_diagonal(p, qc, half_dt);
        for i in 0..N {
            for j in i + 1..N {
                p[(j, i)] = p[(i, j)];
            }
        }
    }

    /// `P <- Phi (P + Qc dt/2) Phi^T + Qc dt/2`, symmetrised.
    #[inline]
    pub fn propagate(
        &mut self,
        p: &mut SMatrix<f64, N, N>,
        f: &SMatrix<f64, N, N>,
        qc: &SMatrix<f64, N, N>,
        dt: f64,
    ) {
        self.transition(f, dt);
        // tmp = P Phi^T = (Phi P)^T; transposed in place it is Phi P; then P = (Phi P) Phi^T,
        // whose upper triangle is kept and mirrored.
        self.propagate_with_last_phi(p, qc, dt);
    }
}

/// `p += s q` for a `q` that is zero outside its 3x3 diagonal blocks (the process noise).
#[inline]
fn add_block_diagonal<const N: usize>(p: &mut SMatrix<f64, N, N>, q: &SMatrix<f64, N, N>, s: f64) {
    for b in (0..N).step_by(3) {
        for c in b..b + 3 {
            for r in b..b + 3 {
                p[(r, c)] += s * q[(r, c)];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dense matrix with entries of both signs and varied magnitudes.
    fn filled<const N: usize>(seed: usize) -> SMatrix<f64, N, N> {
        SMatrix::from_fn(|i, j| (((i * 31 + j * 17 + seed) % 23) as f64 - 11.0) * 0.37)
    }

    fn check_mat_vec<const N: usize>() {
        let a = filled::<N>(3);
        let v = SVector::<f64, N>::from_fn(|i, _| 1.0 - 0.25 * i as f64);
        let want = a * v;
        let got = mat_vec(&a, &v);
        assert!((got - want).norm() <= 1e-14 * want.norm(), "{}", got - want);
        assert_eq!(mat_vec_generic::<N, false>(&a, &v), {
            // The unfused kernel sums in nalgebra's order: column by column.
            let mut s = SVector::<f64, N>::zeros();
            for j in 0..N {
                for r in 0..N {
                    s[r] += a[(r, j)] * v[j];
                }
            }
            s
        });
    }

    #[test]
    fn mat_vec_equals_the_dense_product() {
        check_mat_vec::<15>();
        check_mat_vec::<21>();
    }

    fn check_products<const N: usize>() {
        // A transition with the model's block structure (dense within its blocks) and a
        // symmetric P: the upper triangle of Phi P Phi^T from the two kernels equals the
        // dense product's, for every column length the upper kernel uses.
        let pat_mask = {
            let f = f_structure(N);
            let f2 = mask_product(&f, &f, N / 3);
            let mut m = [[false; MAX_BLOCKS]; MAX_BLOCKS];
            for i in 0..N / 3 {
                for j in 0..N / 3 {
                    m[i][j] = i == j || f[i][j] || f2[i][j];
                }
            }
            m
        };
        let pat = RowPattern::new(&pat_mask, N);
        let phi = SMatrix::<f64, N, N>::from_fn(|i, j| {
            if pat_mask[i / 3][j / 3] {
                filled::<N>(5)[(i, j)] * 0.1 + if i == j { 1.0 } else { 0.0 }
            } else {
                0.0
            }
        });
        let l = filled::<N>(7);
        let p = l * l.transpose();
        let want = phi * p * phi.transpose();
        let mut tmp = SMatrix::<f64, N, N>::zeros();
        mul_transposed(&phi, &pat, &p, &mut tmp);
        tmp.transpose_mut();
        let mut got = SMatrix::<f64, N, N>::zeros();
        mul_transposed_upper(&phi, &pat, &tmp, &mut got);
        // The baseline kernels (no FMA), whichever the CPU runs.
        let mut tmp0 = SMatrix::<f64, N, N>::zeros();
        mul_transposed_generic::<N, false>(&phi, &pat, &p, &mut tmp0);
        tmp0.transpose_mut();
        let mut got0 = SMatrix::<f64, N, N>::zeros();
        mul_transposed_upper_generic::<N, false>(&phi, &pat, &tmp0, &mut got0);
        for c in 0..N {
            for r in 0..=c {
                let w = want[(r, c)];
                for g in [got[(r, c)], got0[(r, c)]] {
                    assert!(
                        (g - w).abs() <= 1e-12 * want.abs().max(),
                        "({r}, {c}): {g} vs {w}"
                    );
                }
            }
        }
    }

    fn check_transition<const N: usize>() {
        // F with the model's structure: its block mask, and sensor rows holding only their
        // diagonal (what `transition` relies on).
        let mask = f_structure(N);
        let f = SMatrix::<f64, N, N>::from_fn(|i, j| {
            let keep = mask[i / 3][j / 3] && (i < 9 || i == j);
            if keep { filled::<N>(11)[(i, j)] } else { 0.0 }
        });
        let dt = 0.01;
        let fdt = f * dt;
        let want = SMatrix::<f64, N, N>::identity() + fdt + fdt * fdt * 0.5;
        for fused in [false, true] {
            let mut prop = CovPropagator::<N>::new();
            if fused {
                prop.transition(&f, dt); // the FMA kernel where the CPU has it
            } else {
                prop.transition_generic::<false>(&f, dt);
            }
            let diff = prop.phi() - want;
            let (d, at) = (diff.abs().max(), diff.iamax_full());
            assert!(
                d <= 1e-15 * want.abs().max(),
                "fused {fused}: {d} at {at:?}"
            );
        }
    }

    #[test]
    fn the_transition_equals_the_dense_series() {
        check_transition::<15>();
        check_transition::<21>();
    }

    #[test]
    fn the_sparse_products_equal_the_dense_product_on_the_upper_triangle() {
        check_products::<15>();
        check_products::<21>();
    }
}
