//! Covariance propagation `P <- Phi P Phi^T + Qd` for the per-sample path.
//!
//! `F` is block sparse (17 of 49 3x3 blocks are structurally non-zero for 21 states), and so is
//! `Phi = I + F dt + (F dt)^2 / 2`. [`CovPropagator`] multiplies only the non-zero blocks, and
//! folds the trapezoidal `Qd = (Phi Qc Phi^T + Qc) dt / 2` into the product as
//! `P <- Phi (P + Qc dt/2) Phi^T + Qc dt/2`, which costs no extra matrix product. No allocation.

use nalgebra::SMatrix;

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
        let mut start = vec![0];
        let mut cols = Vec::new();
        for i in 0..n {
            cols.extend((0..n).filter(|k| mask[i / 3][k / 3]));
            start.push(cols.len());
        }
        Self { start, cols }
    }
}

/// `out = B A^T`: column `i` of the result is `sum_k A[i][k] B[:, k]` over the pattern of `A`.
/// For symmetric `B` this is `(A B)^T`. Each output column is accumulated in a local array
/// (registers) from contiguous columns of `B` and stored once.
#[inline]
fn mul_transposed<const N: usize>(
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
                acc[r] += a_ik * src[r];
            }
        }
        out[i * N..i * N + N].copy_from_slice(&acc);
    }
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

    /// The structural mask of `F` this propagator assumes.
    pub fn f_mask(&self) -> &BlockMask {
        &self.f_mask
    }

    /// The transition matrix of the last call to [`Self::propagate`].
    pub fn phi(&self) -> &SMatrix<f64, N, N> {
        &self.phi
    }

    /// `Phi = I + F dt + (F dt)^2 / 2` into `self.phi`.
    #[inline]
    pub fn transition(&mut self, f: &SMatrix<f64, N, N>, dt: f64) {
        // F F = F (F^T)^T = mul_transposed(F^T, F): column j is sum_k F[k][j] F[:, k].
        let ft = f.transpose();
        mul_transposed(&ft, &self.f_t_pat, f, &mut self.tmp);
        let half_dt2 = 0.5 * dt * dt;
        let fs = f.as_slice();
        let f2 = self.tmp.as_slice();
        for ((p, f), f2) in self.phi.as_mut_slice().iter_mut().zip(fs).zip(f2.iter()) {
            *p = f * dt + f2 * half_dt2;
        }
        for i in 0..N {
            self.phi[(i, i)] += 1.0;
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
        let half_dt = 0.5 * dt;
        add_block_diagonal(p, qc, half_dt);
        // tmp = P Phi^T = (Phi P)^T; transposed in place it is Phi P; then P = (Phi P) Phi^T.
        mul_transposed(&self.phi, &self.phi_pat, p, &mut self.tmp);
        self.tmp.transpose_mut();
        mul_transposed(&self.phi, &self.phi_pat, &self.tmp, p);
        add_block_diagonal(p, qc, half_dt);
        for i in 0..N {
            for j in i + 1..N {
                let m = 0.5 * (p[(i, j)] + p[(j, i)]);
                p[(i, j)] = m;
                p[(j, i)] = m;
            }
        }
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
