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

fn mask_product(a: &BlockMask, b: &BlockMask, nb: usize) -> BlockMask {
    let mut m = [[false; MAX_BLOCKS]; MAX_BLOCKS];
    for i in 0..nb {
        for j in 0..nb {
            m[i][j] = (0..nb).any(|k| a[i][k] && b[k][j]);
        }
    }
    m
}

/// `out = A B` where only the blocks of `A` set in `mask` are non-zero.
#[inline]
fn mul_block_sparse<const N: usize>(
    a: &SMatrix<f64, N, N>,
    mask: &BlockMask,
    b: &SMatrix<f64, N, N>,
    out: &mut SMatrix<f64, N, N>,
) {
    out.fill(0.0);
    for (i, row) in mask.iter().enumerate().take(N / 3) {
        for (k, &set) in row.iter().enumerate().take(N / 3) {
            if set {
                let a_ik = a.fixed_view::<3, 3>(3 * i, 3 * k);
                let b_k = b.fixed_view::<3, N>(3 * k, 0);
                out.fixed_view_mut::<3, N>(3 * i, 0)
                    .gemm(1.0, &a_ik, &b_k, 1.0);
            }
        }
    }
}

/// Propagates the error covariance over one step with the second-order series transition
/// matrix, multiplying only structurally non-zero blocks.
#[derive(Debug, Clone)]
pub struct CovPropagator<const N: usize> {
    f_mask: BlockMask,
    phi_mask: BlockMask,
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
            phi_mask,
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
        mul_block_sparse(f, &self.f_mask, f, &mut self.tmp);
        self.phi.copy_from(&(self.tmp * (0.5 * dt * dt) + f * dt));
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
        let half_q = qc * (0.5 * dt);
        *p += half_q;
        mul_block_sparse(&self.phi, &self.phi_mask, p, &mut self.tmp);
        self.tmp.transpose_mut();
        mul_block_sparse(&self.phi, &self.phi_mask, &self.tmp, p);
        *p += half_q;
        let pt = p.transpose();
        *p += pt;
        *p *= 0.5;
    }
}
