//! The two discretizations of the rod in space and the reference element of the mixed one
//! (docs/model.md, Mixed elements).
//!
//! Both share one form: strain points $a$ (weight $W_a$) carry the strains, velocity nodes
//! $b$ (weight $G_b$) the momenta, and the strain rate at a point is a stencil over the
//! velocity nodes, $\dot\varepsilon_a = \sum_b D_{ab} w_b + C(\varepsilon_a)\sum_b N_{ab} w_b$.
//! The staggered grid is the stencil $D = (-1/h, 1/h)$, $N = (\tfrac12, \tfrac12)$. The mixed
//! elements of degree $k$ put the velocities on continuous polynomials of degree $k$ (nodes at
//! the Gauss-Lobatto points, mass lumped by their weights) and the strains on discontinuous
//! polynomials of degree $k - 1$ (nodes at the $k$ Gauss points, where the strain equation is
//! collocated): $D_{ab} = \psi_b'(s_a)$, $N_{ab} = \psi_b(s_a)$ with $\psi_b$ the Lagrange basis
//! on the Lobatto nodes, $W_a$ the Gauss weights and $G_b$ the Lobatto weights times the
//! element length.

use serde::Serialize;

/// A discretization error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GridError {
    /// The number of cells must be at least 1.
    #[error("discretization field `cells` must be >= 1, got {cells}")]
    NoCells {
        /// The value given.
        cells: usize,
    },
    /// No scheme has this order.
    #[error("discretization field `order` must be 2 (the staggered grid) or 4 (mixed elements of degree 2), got {order}")]
    Order {
        /// The value given.
        order: usize,
    },
    /// The mixed scheme puts every segment on whole elements.
    #[error("discretization field `cells` is {cells}, but order 4 needs at least one element per segment ({segments})")]
    FewerCellsThanSegments {
        /// The value given.
        cells: usize,
        /// Segments of the rod.
        segments: usize,
    },
}

/// The spatial discretization, chosen by `[discretization] order`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// The staggered grid of the paper (second order in space).
    #[default]
    Staggered,
    /// Mixed elements: velocities of degree 2, strains of degree 1 (fourth order).
    MixedP2,
}

/// Orders of accuracy in space that `[discretization] order` accepts.
pub const ORDERS: [usize; 2] = [2, 4];

impl Scheme {
    /// The scheme of order `order` in space (2: staggered, 4: mixed P2/P1).
    pub fn from_order(order: usize) -> Result<Self, GridError> {
        match order {
            2 => Ok(Self::Staggered),
            4 => Ok(Self::MixedP2),
            _ => Err(GridError::Order { order }),
        }
    }
    /// Order of convergence of the frequencies in the element length.
    pub fn order(self) -> usize {
        match self {
            Self::Staggered => 2,
            Self::MixedP2 => 4,
        }
    }
    /// Nodes per cell (strain points and velocity nodes each).
    pub fn nodes_per_cell(self) -> usize {
        match self {
            Self::Staggered => 1,
            Self::MixedP2 => 2,
        }
    }
    /// Name, as in summaries.
    pub fn name(self) -> &'static str {
        match self {
            Self::Staggered => "staggered",
            Self::MixedP2 => "mixed_p2",
        }
    }
}

/// The reference element $[0, 1]$ of the mixed scheme, degree $k$: Lobatto nodes and weights
/// (velocities), Gauss points and weights (strains), and the Lagrange basis on the Lobatto
/// nodes and its derivative at the Gauss points.
#[derive(Debug, Clone, PartialEq)]
pub struct ReferenceElement {
    /// Lobatto nodes on [0, 1], k + 1 of them.
    pub lobatto: Vec<f64>,
    /// Their weights (summing to 1).
    pub lobatto_weights: Vec<f64>,
    /// Gauss points on [0, 1], k of them.
    pub gauss: Vec<f64>,
    /// Their weights (summing to 1).
    pub gauss_weights: Vec<f64>,
    /// `value[a][b]` = $\psi_b(\xi_a)$ at Gauss point a.
    pub value: Vec<Vec<f64>>,
    /// `slope[a][b]` = $\psi_b'(\xi_a)$ on [0, 1].
    pub slope: Vec<Vec<f64>>,
    /// Per stretch between consecutive Lobatto nodes: its length (fraction of the element) and
    /// the weights that interpolate the strain polynomial from the Gauss points to the stretch's
    /// two Gauss points, where the fourth-order Magnus step of the reconstruction reads it.
    pub magnus: Vec<(f64, [Vec<f64>; 2])>,
}

impl ReferenceElement {
    /// The element of degree 2: Lobatto (0, 1/2, 1) with Simpson's weights, Gauss
    /// $\tfrac12 \mp \tfrac{\sqrt3}{6}$ with weights 1/2.
    pub fn p2() -> Self {
        let c = 3f64.sqrt() / 6.0;
        let lobatto = vec![0.0, 0.5, 1.0];
        let gauss = vec![0.5 - c, 0.5 + c];
        let value = gauss
            .iter()
            .map(|&x| lagrange(&lobatto, x).0)
            .collect::<Vec<_>>();
        let slope = gauss.iter().map(|&x| lagrange(&lobatto, x).1).collect();
        let magnus = lobatto
            .windows(2)
            .map(|w| {
                let at = |t: f64| lagrange(&gauss, w[0] + (w[1] - w[0]) * t).0;
                (w[1] - w[0], [at(0.5 - c), at(0.5 + c)])
            })
            .collect();
        Self {
            magnus,
            lobatto,
            lobatto_weights: vec![1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0],
            gauss,
            gauss_weights: vec![0.5, 0.5],
            value,
            slope,
        }
    }
    /// Degree k.
    pub fn degree(&self) -> usize {
        self.gauss.len()
    }
}

/// Values and derivatives at `x` of the Lagrange basis on `nodes`.
pub fn lagrange(nodes: &[f64], x: f64) -> (Vec<f64>, Vec<f64>) {
    let n = nodes.len();
    let mut value = vec![0.0; n];
    let mut slope = vec![0.0; n];
    for b in 0..n {
        let others = || (0..n).filter(move |&i| i != b);
        let den: f64 = others().map(|i| nodes[b] - nodes[i]).product();
        value[b] = others().map(|i| x - nodes[i]).product::<f64>() / den;
        slope[b] = others()
            .map(|j| {
                others()
                    .filter(|&i| i != j)
                    .map(|i| x - nodes[i])
                    .product::<f64>()
            })
            .sum::<f64>()
            / den;
    }
    (value, slope)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The quadratures integrate what the scheme needs exactly: Gauss (2 points) to degree 3,
    /// Lobatto (3 points) to degree 3; the basis is a partition of unity whose slopes sum to 0
    /// and reproduce x^2.
    #[test]
    fn the_p2_element_integrates_and_interpolates_exactly() {
        let e = ReferenceElement::p2();
        for p in 0..=3 {
            let exact = 1.0 / (p as f64 + 1.0);
            let g: f64 = e
                .gauss
                .iter()
                .zip(&e.gauss_weights)
                .map(|(x, w)| w * x.powi(p))
                .sum();
            let l: f64 = e
                .lobatto
                .iter()
                .zip(&e.lobatto_weights)
                .map(|(x, w)| w * x.powi(p))
                .sum();
            assert!(
                (g - exact).abs() < 1e-15 && (l - exact).abs() < 1e-15,
                "{p}"
            );
        }
        for (a, &x) in e.gauss.iter().enumerate() {
            assert!((e.value[a].iter().sum::<f64>() - 1.0).abs() < 1e-15);
            assert!(e.slope[a].iter().sum::<f64>().abs() < 1e-14);
            let sq: f64 = e
                .lobatto
                .iter()
                .zip(&e.slope[a])
                .map(|(n, d)| n * n * d)
                .sum();
            assert!((sq - 2.0 * x).abs() < 1e-14);
        }
    }
}
