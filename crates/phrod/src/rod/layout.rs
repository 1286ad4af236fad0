//! Where the nodes of a discretization lie, what they weigh and what they carry: the strain
//! points with their stencils over the velocity nodes, both schemes of [`super::scheme`]
//! (docs/model.md, Staggered grid and Mixed elements).

use super::model::Rod;
use super::scheme::{GridError, ReferenceElement, Scheme};

/// Most velocity nodes in one stencil (the mixed P2 element: 3).
pub const MAX_STENCIL: usize = 3;

/// The strain rate of one strain point as a stencil over consecutive velocity nodes
/// `first .. first + len` (node 0 is the clamp): derivative weights `d` (1/m) and
/// interpolation weights `avg` (1), and the strain point's weight (m; 1 for the free end's
/// boundary point, whose rows are the tip port's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stencil {
    /// First velocity node.
    pub first: usize,
    /// Number of velocity nodes.
    pub len: usize,
    /// $D_{ab}$, 1/m.
    pub d: [f64; MAX_STENCIL],
    /// $N_{ab}$, 1.
    pub avg: [f64; MAX_STENCIL],
    /// $W_a$, m (1 at the free end's boundary point).
    pub weight: f64,
    /// $(W_a / G_b) D_{ab}$ and $(W_a / G_b) N_{ab}$: the coefficients of $-A_a^T$ in the
    /// velocity rows, weighted by the strain point over each velocity node (the clamp's
    /// boundary rows weigh 1). Derived from the weights by [`Layout::new`].
    pub back_d: [f64; MAX_STENCIL],
    /// See `back_d`.
    pub back_avg: [f64; MAX_STENCIL],
}

/// The nodes of a discretized rod and the coefficients they carry; strain-point vectors have
/// n + 1 entries (the last is the free end's boundary point), velocity-node vectors n.
#[derive(Debug, Clone)]
pub struct Layout {
    /// Cells (staggered) or elements (mixed).
    pub cells: usize,
    /// Strain points: arc length, stencil.
    pub strain_s: Vec<f64>,
    /// Stencils of the strain points.
    pub stencils: Vec<Stencil>,
    /// Arc length of velocity nodes 0 (the clamp) ..= n.
    pub velocity_s: Vec<f64>,
    /// $G_b$ of velocity nodes 1..=n, m.
    pub velocity_weight: Vec<f64>,
    /// Stiffness and Kelvin-Voigt coefficients per strain point.
    pub k_se: Vec<[f64; 3]>,
    /// Bending and torsion stiffness.
    pub k_bt: Vec<[f64; 3]>,
    /// Shear and extension damping.
    pub b_se: Vec<[f64; 3]>,
    /// Bending and torsion damping.
    pub b_bt: Vec<[f64; 3]>,
    /// Mass and rotary inertia per unit length of each velocity node (its lumped mass over
    /// $G_b$).
    pub rho_a: Vec<f64>,
    /// Rotary inertia per unit length.
    pub rho_i: Vec<[f64; 3]>,
    /// The elements (start, length), m, of the mixed scheme (empty for the staggered grid).
    pub elements: Vec<(f64, f64)>,
    /// Length of the free end's half cell over h (staggered: 1/2, or 0 with a tip body).
    pub tip_arm: f64,
    /// The spacing h: the cell (staggered) or the mean element length (mixed), m.
    pub h: f64,
    /// The reference element (mixed only).
    pub reference: Option<ReferenceElement>,
}

impl Layout {
    /// The layout of `rod` on `cells` cells of `scheme`.
    pub fn new(rod: &Rod, cells: usize, scheme: Scheme) -> Result<Self, GridError> {
        if cells == 0 {
            return Err(GridError::NoCells { cells });
        }
        let mut layout = match scheme {
            Scheme::Staggered => staggered(rod, cells),
            Scheme::MixedP2 => mixed(rod, cells, &ReferenceElement::p2())?,
        };
        let weights = &layout.velocity_weight;
        for st in layout.stencils.iter_mut() {
            for i in 0..st.len {
                let node = st.first + i;
                let to_row = st.weight / if node == 0 { 1.0 } else { weights[node - 1] };
                st.back_d[i] = to_row * st.d[i];
                st.back_avg[i] = to_row * st.avg[i];
            }
        }
        Ok(layout)
    }
}

/// The damping of a stretch with stiffness (kse, kbt): the rod's own for a uniform rod, else
/// the clamp's retardation times times the local stiffness.
fn damping_of(rod: &Rod, kse: [f64; 3], kbt: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    if rod.segments.is_empty() {
        return (rod.damping.shear_extension, rod.damping.bending_torsion);
    }
    let (tau_se, tau_bt) = rod.retardation_times();
    (
        [0, 1, 2].map(|i| tau_se[i] * kse[i]),
        [0, 1, 2].map(|i| tau_bt[i] * kbt[i]),
    )
}

/// The staggered grid: n cells, $h = L/(n + \tfrac12)$ (or L/n with a tip body); strain node
/// k at $(k - \tfrac12)h$ with the harmonic-mean stiffness of its cell, velocity node j at
/// jh with the mass of its dual cell.
fn staggered(rod: &Rod, n: usize) -> Layout {
    let length = rod.length;
    let (h, tip_arm) = match rod.tip_body {
        None => (length / (n as f64 + 0.5), 0.5),
        Some(_) => (length / n as f64, 0.0),
    };
    let uniform = rod.segments.is_empty();
    let mut l = Layout {
        cells: n,
        strain_s: vec![],
        stencils: vec![],
        velocity_s: (0..=n).map(|j| j as f64 * h).collect(),
        velocity_weight: vec![h; n],
        k_se: vec![],
        k_bt: vec![],
        b_se: vec![],
        b_bt: vec![],
        rho_a: vec![],
        rho_i: vec![],
        elements: vec![],
        tip_arm,
        h,
        reference: None,
    };
    for k in 1..=n + 1 {
        let (a, b) = (
            (k - 1) as f64 * h,
            if k > n { length } else { k as f64 * h },
        );
        let (kse, kbt) = if b > a {
            rod.mean_stiffness(a, b)
        } else {
            let local = rod.local(length);
            (local.k_se, local.k_bt)
        };
        let (bse, bbt) = damping_of(rod, kse, kbt);
        l.k_se.push(kse);
        l.k_bt.push(kbt);
        l.b_se.push(bse);
        l.b_bt.push(bbt);
        l.strain_s
            .push(if k > n { length } else { (k as f64 - 0.5) * h });
        l.stencils.push(if k <= n {
            Stencil {
                first: k - 1,
                len: 2,
                d: [-1.0 / h, 1.0 / h, 0.0],
                avg: [0.5, 0.5, 0.0],
                weight: h,
                back_d: [0.0; MAX_STENCIL],
                back_avg: [0.0; MAX_STENCIL],
            }
        } else {
            // the free end's half cell: its rows are the tip port's (weight 1)
            Stencil {
                first: n,
                len: 1,
                d: [-1.0, 0.0, 0.0],
                avg: [tip_arm * h, 0.0, 0.0],
                weight: 1.0,
                back_d: [0.0; MAX_STENCIL],
                back_avg: [0.0; MAX_STENCIL],
            }
        });
    }
    for j in 1..=n {
        let (rho_a, rho_i) = if uniform && (j < n || rod.tip_body.is_none()) {
            (rod.mass_per_length(), rod.inertia_per_length())
        } else {
            let lo = (j as f64 - 0.5) * h;
            let hi = if j == n { length } else { (j as f64 + 0.5) * h };
            let (mut m, mut ri) = rod.stretch_inertia(lo, hi);
            if let (true, Some(body)) = (j == n, rod.tip_body) {
                m += body.mass;
                for (r, b) in ri.iter_mut().zip(body.rotary_inertia) {
                    *r += b;
                }
            }
            (m / h, ri.map(|v| v / h))
        };
        l.rho_a.push(rho_a);
        l.rho_i.push(rho_i);
    }
    l
}

/// The element boundaries: `cells` elements spread over the segments in proportion to their
/// lengths (at least one each, by largest remainders), uniform within a segment, so that no
/// element straddles a change of section.
fn element_bounds(rod: &Rod, cells: usize) -> Result<Vec<(f64, f64)>, GridError> {
    let pieces: Vec<f64> = if rod.segments.is_empty() {
        vec![rod.length]
    } else {
        rod.segments.iter().map(|s| s.length).collect()
    };
    if cells < pieces.len() {
        return Err(GridError::FewerCellsThanSegments {
            cells,
            segments: pieces.len(),
        });
    }
    let total: f64 = pieces.iter().sum();
    let spare = (cells - pieces.len()) as f64;
    let share: Vec<f64> = pieces.iter().map(|p| spare * p / total).collect();
    let mut count: Vec<usize> = share.iter().map(|s| 1 + s.floor() as usize).collect();
    let mut order: Vec<usize> = (0..pieces.len()).collect();
    order.sort_by(|&a, &b| (share[b] - share[b].floor()).total_cmp(&(share[a] - share[a].floor())));
    let mut left = cells - count.iter().sum::<usize>();
    for &i in order.iter().cycle() {
        if left == 0 {
            break;
        }
        count[i] += 1;
        left -= 1;
    }
    let mut bounds = Vec::with_capacity(cells);
    let mut start = 0.0;
    for (piece, c) in pieces.iter().zip(count) {
        let len = piece / c as f64;
        for e in 0..c {
            bounds.push((start + e as f64 * len, len));
        }
        start += piece;
    }
    Ok(bounds)
}

/// Mixed elements of the reference element `re`: velocity nodes at the Lobatto points (mass
/// lumped by their weights, the tip body's added at the free end), strain points at the Gauss
/// points with the stiffness there; coefficients read inside the element, so that a change of
/// section at an element boundary is taken from the correct side.
fn mixed(rod: &Rod, cells: usize, re: &ReferenceElement) -> Result<Layout, GridError> {
    let k = re.degree();
    let elements = element_bounds(rod, cells)?;
    let n = k * cells;
    let mut velocity_s = vec![0.0; n + 1];
    let mut weight = vec![0.0; n + 1];
    let mut mass = vec![0.0; n + 1];
    let mut rotary = vec![[0.0; 3]; n + 1];
    let mut l = Layout {
        cells,
        strain_s: vec![],
        stencils: vec![],
        velocity_s: vec![],
        velocity_weight: vec![],
        k_se: vec![],
        k_bt: vec![],
        b_se: vec![],
        b_bt: vec![],
        rho_a: vec![],
        rho_i: vec![],
        elements: elements.clone(),
        tip_arm: 0.0,
        h: rod.length / cells as f64,
        reference: Some(re.clone()),
    };
    let inside = |s0: f64, len: f64, s: f64| s.clamp(s0 + 1e-9 * len, s0 + len * (1.0 - 1e-9));
    for (e, &(s0, len)) in elements.iter().enumerate() {
        for (b, (&xi, &w)) in re.lobatto.iter().zip(&re.lobatto_weights).enumerate() {
            let node = k * e + b;
            let s = s0 + xi * len;
            velocity_s[node] = s;
            let local = rod.local(inside(s0, len, s));
            weight[node] += w * len;
            mass[node] += w * len * local.rho_a;
            for (r, v) in rotary[node].iter_mut().zip(local.rho_i) {
                *r += w * len * v;
            }
        }
        for (a, (&xi, &w)) in re.gauss.iter().zip(&re.gauss_weights).enumerate() {
            let s = s0 + xi * len;
            let local = rod.local(inside(s0, len, s));
            let (bse, bbt) = damping_of(rod, local.k_se, local.k_bt);
            l.strain_s.push(s);
            l.k_se.push(local.k_se);
            l.k_bt.push(local.k_bt);
            l.b_se.push(bse);
            l.b_bt.push(bbt);
            let mut st = Stencil {
                first: k * e,
                len: k + 1,
                d: [0.0; MAX_STENCIL],
                avg: [0.0; MAX_STENCIL],
                weight: w * len,
                back_d: [0.0; MAX_STENCIL],
                back_avg: [0.0; MAX_STENCIL],
            };
            for b in 0..=k {
                st.d[b] = re.slope[a][b] / len;
                st.avg[b] = re.value[a][b];
            }
            l.stencils.push(st);
        }
    }
    if let Some(body) = rod.tip_body {
        mass[n] += body.mass;
        for (r, b) in rotary[n].iter_mut().zip(body.rotary_inertia) {
            *r += b;
        }
    }
    // the free end: velocity node n, whose row takes the tip loads (weight 1)
    let tip = rod.local(inside(
        elements[cells - 1].0,
        elements[cells - 1].1,
        rod.length,
    ));
    let (bse, bbt) = damping_of(rod, tip.k_se, tip.k_bt);
    l.strain_s.push(rod.length);
    l.k_se.push(tip.k_se);
    l.k_bt.push(tip.k_bt);
    l.b_se.push(bse);
    l.b_bt.push(bbt);
    l.stencils.push(Stencil {
        first: n,
        len: 1,
        d: [-1.0, 0.0, 0.0],
        avg: [0.0; MAX_STENCIL],
        weight: 1.0,
        back_d: [0.0; MAX_STENCIL],
        back_avg: [0.0; MAX_STENCIL],
    });
    l.velocity_weight = weight[1..].to_vec();
    l.rho_a = (1..=n).map(|j| mass[j] / weight[j]).collect();
    l.rho_i = (1..=n).map(|j| rotary[j].map(|r| r / weight[j])).collect();
    l.velocity_s = velocity_s;
    Ok(l)
}
