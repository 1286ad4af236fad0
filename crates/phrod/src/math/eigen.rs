//! Eigenvalues of a general real matrix by faer's unblocked double-shift QR
//! (the Francis algorithm with exceptional shifts and an iteration limit, as LAPACK's dlahqr)
//! instead of its blocked multishift QR with aggressive early deflation. The latter's
//! reordering of the deflated eigenvalues was found to loop without end on closed loops of
//! the scanner, whose two identical axes give every eigenvalue twice (faer 0.24.4; 9 of 64
//! vertices of a +-5 % box hung `phrod margins`, docs/decisions.md 52). The unblocked QR ends
//! or reports non-convergence; for the few hundred states of a linearized loop it is about as
//! fast. (Eigenvectors stay with faer's own solver, which has not hung on a plant.)

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
use faer::{c64, Auto, Mat, MatRef, Par, Spec};

/// The QR iteration did not converge.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("the eigenvalue iteration did not converge")]
pub struct NoConvergence;

fn params() -> Spec<EvdParams, f64> {
    let mut p = <EvdParams as Auto<f64>>::auto();
    // below this size faer runs the unblocked QR: always
    p.schur.blocking_threshold = usize::MAX;
    Spec::new(p)
}

/// The eigenvalues of `a` by the unblocked QR.
fn unblocked(a: MatRef<'_, f64>) -> Result<Vec<c64>, NoConvergence> {
    let n = a.nrows();
    let mut re = Diag::<f64>::zeros(n);
    let mut im = Diag::<f64>::zeros(n);
    let mut buffer = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        ComputeEigenvectors::No,
        Par::Seq,
        params(),
    ));
    evd::evd_real(
        a,
        re.as_mut(),
        im.as_mut(),
        None,
        None,
        Par::Seq,
        MemStack::new(&mut buffer),
        params(),
    )
    .map_err(|_| NoConvergence)?;
    Ok(re
        .column_vector()
        .iter()
        .zip(im.column_vector().iter())
        .map(|(r, i)| c64::new(*r, *i))
        .collect())
}

/// `a` balanced by a diagonal similarity of powers of 2 (Parlett and Reinsch, "Balancing a
/// matrix for calculation of eigenvalues and eigenvectors", Numer. Math. 13, 1969): each
/// row and column brought to comparable norms, the eigenvalues unchanged and better
/// conditioned. A closed loop mixes energy coordinates with controller states of other
/// scales (integrals in m s, filtered velocities in m/s).
fn balanced(a: MatRef<'_, f64>) -> Mat<f64> {
    let n = a.nrows();
    let mut b = a.to_owned();
    for _ in 0..100 {
        let mut converged = true;
        for i in 0..n {
            let (mut c, mut r) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    c += b[(j, i)].abs();
                    r += b[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let (mut f, s) = (1.0, c + r);
            let (mut c2, r2) = (c, r);
            while c2 < r2 / 2.0 {
                f *= 2.0;
                c2 *= 4.0;
            }
            while c2 >= r2 * 2.0 {
                f /= 2.0;
                c2 /= 4.0;
            }
            if (c * f + r / f) < 0.95 * s {
                converged = false;
                for j in 0..n {
                    b[(i, j)] /= f;
                    b[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
    b
}

/// The eigenvalues of the square matrix `a`: balanced, by the unblocked QR, and if that does
/// not converge by faer's blocked QR.
pub fn eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<c64>, NoConvergence> {
    let b = balanced(a);
    if let Ok(values) = unblocked(b.as_ref()) {
        return Ok(values);
    }
    // faer's blocked QR on the balanced matrix (its reordering can loop on exactly repeated
    // eigenvalues, which the unblocked QR handles: this is the rarer case)
    b.eigenvalues().map_err(|_| NoConvergence)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The eigenvalues of a matrix with real and complex, single and repeated eigenvalues
    /// (two identical damped oscillators and a real pole, coupled one way), badly scaled.
    #[test]
    fn eigenvalues_of_repeated_pairs() {
        let block = [[0.0, 1.0], [-4.0, -0.1]];
        let mut a = Mat::<f64>::zeros(5, 5);
        for k in 0..2 {
            for i in 0..2 {
                for j in 0..2 {
                    a[(2 * k + i, 2 * k + j)] = block[i][j];
                }
            }
        }
        a[(4, 4)] = -3.0;
        a[(0, 4)] = 0.5e6;
        a[(4, 0)] = 0.0;
        let mut only = eigenvalues(a.as_ref()).unwrap();
        only.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        assert!((only[0] - c64::new(-3.0, 0.0)).norm() < 1e-12);
        // -0.05 +- i sqrt(4 - 0.0025), twice each
        let w = (4.0f64 - 0.0025).sqrt();
        for z in [c64::new(-0.05, w), c64::new(-0.05, -w)] {
            assert_eq!(only.iter().filter(|x| (**x - z).norm() < 1e-9).count(), 2);
        }
    }
}
