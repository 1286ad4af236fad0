//! Eigenvalues and eigenvectors of a general real matrix by faer's unblocked double-shift QR
//! (the Francis algorithm with exceptional shifts and an iteration limit, as LAPACK's dlahqr)
//! instead of its blocked multishift QR with aggressive early deflation. The latter's
//! reordering of the deflated eigenvalues was found to loop without end on closed loops of
//! the scanner, whose two identical axes give every eigenvalue twice (faer 0.24.4; 9 of 64
//! vertices of a +-5 % box hung `phrod margins`, docs/decisions.md 52). The unblocked QR ends
//! or reports non-convergence; for the few hundred states of a linearized loop it is about as
//! fast.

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

/// The real and imaginary parts of the eigenvalues and the packed real eigenvectors.
type RealEvd = (Diag<f64>, Diag<f64>, Mat<f64>);

/// Real EVD of `a`: eigenvalue parts and, if asked, the real right eigenvectors in LAPACK's
/// packing (a complex pair's vector is u_j +- i u_{j+1}).
fn evd(a: MatRef<'_, f64>, vectors: bool) -> Result<RealEvd, NoConvergence> {
    let n = a.nrows();
    let mut re = Diag::zeros(n);
    let mut im = Diag::zeros(n);
    let mut u = Mat::zeros(if vectors { n } else { 0 }, if vectors { n } else { 0 });
    let want = if vectors {
        ComputeEigenvectors::Yes
    } else {
        ComputeEigenvectors::No
    };
    let mut buffer = MemBuffer::new(evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        want,
        Par::Seq,
        params(),
    ));
    evd::evd_real(
        a,
        re.as_mut(),
        im.as_mut(),
        None,
        vectors.then(|| u.as_mut()),
        Par::Seq,
        MemStack::new(&mut buffer),
        params(),
    )
    .map_err(|_| NoConvergence)?;
    Ok((re, im, u))
}

/// The eigenvalues of the square matrix `a`.
pub fn eigenvalues(a: MatRef<'_, f64>) -> Result<Vec<c64>, NoConvergence> {
    let (re, im, _) = evd(a, false)?;
    Ok(re
        .column_vector()
        .iter()
        .zip(im.column_vector().iter())
        .map(|(r, i)| c64::new(*r, *i))
        .collect())
}

/// The eigenvalues of `a` and its right eigenvectors (columns, in the same order).
pub fn eigen(a: MatRef<'_, f64>) -> Result<(Vec<c64>, Mat<c64>), NoConvergence> {
    let n = a.nrows();
    let (re, im, u) = evd(a, true)?;
    let (re, im) = (re.column_vector(), im.column_vector());
    let values: Vec<c64> = (0..n).map(|j| c64::new(re[j], im[j])).collect();
    let mut v = Mat::<c64>::zeros(n, n);
    let mut j = 0;
    while j < n {
        if im[j] != 0.0 && j + 1 < n {
            for i in 0..n {
                let (x, y) = (u[(i, j)], u[(i, j + 1)]);
                v[(i, j)] = c64::new(x, y);
                v[(i, j + 1)] = c64::new(x, -y);
            }
            j += 2;
        } else {
            for i in 0..n {
                v[(i, j)] = c64::new(u[(i, j)], 0.0);
            }
            j += 1;
        }
    }
    Ok((values, v))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A V = V Lambda to round-off for a matrix with real and complex, single and repeated
    /// eigenvalues (two identical damped oscillators and a real pole, coupled by nothing).
    #[test]
    fn eigenpairs_satisfy_their_equation() {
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
        a[(0, 4)] = 0.5;
        let (values, v) = eigen(a.as_ref()).unwrap();
        for (j, l) in values.iter().enumerate() {
            for i in 0..5 {
                let av: c64 = (0..5).map(|k| v[(k, j)] * a[(i, k)]).sum();
                assert!((av - v[(i, j)] * *l).norm() < 1e-12, "pair {j}, row {i}");
            }
        }
        let mut only = eigenvalues(a.as_ref()).unwrap();
        only.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        assert!((only[0] - c64::new(-3.0, 0.0)).norm() < 1e-12);
        // -0.05 +- i sqrt(4 - 0.0025), twice
        let w = (4.0f64 - 0.0025).sqrt();
        assert_eq!(
            only.iter()
                .filter(|z| (**z - c64::new(-0.05, w)).norm() < 1e-9)
                .count(),
            2
        );
    }
}
