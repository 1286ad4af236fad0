//! Power-preserving interconnection of two port-Hamiltonian systems through conjugate ports.
//!
//! System A offers a port `a` whose output does not depend on its own input there (a
//! velocity-like, "flow" output such as the piezo's velocity); system B receives it at port
//! `b`. The coupling is a transformer with matrix G (dim b x dim a):
//! $$u_b = G\,y_a, \qquad u_a = -G^T y_b,$$
//! so the power exchanged cancels exactly, $y_a^T u_a + y_b^T u_b = -y_a^T G^T y_b + y_b^T G y_a = 0$,
//! and the composite is again port-Hamiltonian, with state $[x_A; x_B]$, Hamiltonian
//! $H_A + H_B$, the dissipation of both, and as inputs the remaining ports of A then of B.
//! A coupling given with both directions is checked for this skew structure; one that would
//! create or destroy energy is rejected with an error naming the ports.

use super::{Port, PortHamiltonian};
use crate::math::Real;
use std::ops::Range;

/// An interconnection that cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum InterconnectionError {
    /// A port index that does not exist.
    #[error("system {system} has no port number {port} (it has {count})")]
    NoPort {
        /// "A" or "B".
        system: &'static str,
        /// The index given.
        port: usize,
        /// Number of ports.
        count: usize,
    },
    /// The coupling matrix does not match the port sizes.
    #[error("coupling of ports `{a}` (size {a_dim}) and `{b}` (size {b_dim}): matrix is {rows} x {cols}, expected {b_dim} x {a_dim}")]
    Shape {
        /// Port of A.
        a: String,
        /// Port of B.
        b: String,
        /// Size of port a.
        a_dim: usize,
        /// Size of port b.
        b_dim: usize,
        /// Rows given.
        rows: usize,
        /// Columns given.
        cols: usize,
    },
    /// The return path is not -G^T: the interconnection would not preserve power.
    #[error("interconnection of ports `{a}` and `{b}` is not power-preserving: the return gain must be -G^T (entry ({row}, {col}) is {got}, expected {expected})")]
    NotPowerPreserving {
        /// Port of A.
        a: String,
        /// Port of B.
        b: String,
        /// Row of the offending entry of the return matrix.
        row: usize,
        /// Column.
        col: usize,
        /// Entry given.
        got: f64,
        /// Entry required.
        expected: f64,
    },
    /// Port `a`'s output depends on its input: an algebraic loop.
    #[error("output of port `{a}` depends on its input (direct feedthrough): the interconnection would be an algebraic loop")]
    Feedthrough {
        /// Port of A.
        a: String,
    },
}

/// Two systems coupled through a port pair.
#[derive(Debug, Clone)]
pub struct Coupled<A, B> {
    a: A,
    b: B,
    a_port: Range<usize>,
    b_port: Range<usize>,
    /// G, row-major, dim b x dim a.
    g: Vec<Vec<f64>>,
    ports: Vec<Port>,
    /// For each composite input entry: (system 0 = A / 1 = B, index in that system's input).
    input_map: Vec<(u8, usize)>,
    /// Runs `(composite start, A's start, length)` of the input entries that go to A (copied
    /// slice by slice); likewise B.
    a_inputs: Vec<(usize, usize, usize)>,
    b_inputs: Vec<(usize, usize, usize)>,
    q: Vec<f64>,
    bandwidth: usize,
}

impl<A: PortHamiltonian, B: PortHamiltonian> Coupled<A, B> {
    /// Couple port `a_port` of `a` to port `b_port` of `b` with $u_b = G y_a$, $u_a = -G^T y_b$.
    /// `b_to_a`, if given, must equal $-G^T$ (it is checked, to catch sign errors).
    pub fn new(
        a: A,
        a_port: usize,
        b: B,
        b_port: usize,
        g: Vec<Vec<f64>>,
        b_to_a: Option<Vec<Vec<f64>>>,
    ) -> Result<Self, InterconnectionError> {
        let pa = a.ports();
        let pb = b.ports();
        let port_a = pa
            .get(a_port)
            .cloned()
            .ok_or(InterconnectionError::NoPort {
                system: "A",
                port: a_port,
                count: pa.len(),
            })?;
        let port_b = pb
            .get(b_port)
            .cloned()
            .ok_or(InterconnectionError::NoPort {
                system: "B",
                port: b_port,
                count: pb.len(),
            })?;
        let (da, db) = (port_a.range.len(), port_b.range.len());
        if g.len() != db || g.iter().any(|r| r.len() != da) {
            return Err(InterconnectionError::Shape {
                a: port_a.name.clone(),
                b: port_b.name.clone(),
                a_dim: da,
                b_dim: db,
                rows: g.len(),
                cols: g.first().map_or(0, |r| r.len()),
            });
        }
        if let Some(back) = &b_to_a {
            check_return_path(&g, back, &port_a, &port_b)?;
        }
        check_no_feedthrough(&a, &port_a)?;
        let mut ports = Vec::new();
        let mut input_map = Vec::new();
        for (sys, list, skip) in [(0u8, &pa, a_port), (1u8, &pb, b_port)] {
            for (k, p) in list.iter().enumerate() {
                if k == skip {
                    continue;
                }
                let start = input_map.len();
                input_map.extend(p.range.clone().map(|i| (sys, i)));
                ports.push(Port {
                    name: p.name.clone(),
                    range: start..input_map.len(),
                });
            }
        }
        let split = |which: u8| -> Vec<(usize, usize, usize)> {
            let mut runs: Vec<(usize, usize, usize)> = Vec::new();
            for (k, &(sys, i)) in input_map.iter().enumerate() {
                if sys != which {
                    continue;
                }
                match runs.last_mut() {
                    Some((k0, i0, len)) if *k0 + *len == k && *i0 + *len == i => *len += 1,
                    _ => runs.push((k, i, 1)),
                }
            }
            runs
        };
        let (a_inputs, b_inputs) = (split(0), split(1));
        let mut q = a.hessian_diagonal().to_vec();
        q.extend_from_slice(b.hessian_diagonal());
        // the coupling rows/columns join A's port support with B's, placed after A's states
        let sa = a.port_state_support(a_port);
        let sb = b.port_state_support(b_port);
        let na = a.state_dim();
        let reach = (na + sb.end)
            .saturating_sub(sa.start)
            .max((na + sb.start).abs_diff(sa.end));
        let bandwidth = a.half_bandwidth().max(b.half_bandwidth()).max(reach);
        Ok(Self {
            a_port: port_a.range,
            b_port: port_b.range,
            a,
            b,
            g,
            ports,
            input_map,
            a_inputs,
            b_inputs,
            q,
            bandwidth,
        })
    }

    /// System A.
    pub fn first(&self) -> &A {
        &self.a
    }
    /// System B.
    pub fn second(&self) -> &B {
        &self.b
    }
    /// The states of A within a composite state.
    pub fn first_state<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[..self.a.state_dim()]
    }
    /// The states of B within a composite state.
    pub fn second_state<'a>(&self, x: &'a [f64]) -> &'a [f64] {
        &x[self.a.state_dim()..]
    }
}

/// The return path `back` (B to A) must be -G^T (power preserving) and of its shape.
fn check_return_path(
    g: &[Vec<f64>],
    back: &[Vec<f64>],
    port_a: &Port,
    port_b: &Port,
) -> Result<(), InterconnectionError> {
    let (da, db) = (port_a.range.len(), port_b.range.len());
    if back.len() != da || back.iter().any(|r| r.len() != db) {
        return Err(InterconnectionError::Shape {
            a: port_b.name.clone(),
            b: port_a.name.clone(),
            a_dim: db,
            b_dim: da,
            rows: back.len(),
            cols: back.first().map_or(0, |r| r.len()),
        });
    }
    for (i, row) in back.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            let expected = -g[j][i];
            if (v - expected).abs() > 1e-12 * (1.0 + expected.abs()) {
                return Err(InterconnectionError::NotPowerPreserving {
                    a: port_a.name.clone(),
                    b: port_b.name.clone(),
                    row: i,
                    col: j,
                    got: v,
                    expected,
                });
            }
        }
    }
    Ok(())
}

/// No feedthrough at port a of `a`: its output must not move with its input.
fn check_no_feedthrough<A: PortHamiltonian>(
    a: &A,
    port_a: &Port,
) -> Result<(), InterconnectionError> {
    let x = vec![0.0; a.state_dim()];
    let mut u = vec![0.0; a.input_dim()];
    let mut xdot = vec![0.0; a.state_dim()];
    let mut y0 = vec![0.0; a.input_dim()];
    let mut y1 = vec![0.0; a.input_dim()];
    a.flow(&x, &u, &mut xdot, &mut y0);
    for i in port_a.range.clone() {
        u[i] = 1.0;
    }
    a.flow(&x, &u, &mut xdot, &mut y1);
    if port_a.range.clone().any(|i| y1[i] != y0[i]) {
        return Err(InterconnectionError::Feedthrough {
            a: port_a.name.clone(),
        });
    }
    Ok(())
}

impl<A: PortHamiltonian, B: PortHamiltonian> PortHamiltonian for Coupled<A, B> {
    fn state_dim(&self) -> usize {
        self.a.state_dim() + self.b.state_dim()
    }
    fn input_dim(&self) -> usize {
        self.input_map.len()
    }
    fn half_bandwidth(&self) -> usize {
        self.bandwidth
    }
    fn hessian_diagonal(&self) -> &[f64] {
        &self.q
    }
    fn ports(&self) -> Vec<Port> {
        self.ports.clone()
    }
    fn jacobian_regime(&self, x: &[f64]) -> u64 {
        let na = self.a.state_dim();
        let a = self.a.jacobian_regime(&x[..na]);
        let b = self.b.jacobian_regime(&x[na..]);
        a ^ b.rotate_left(17).wrapping_mul(0x9e37_79b9_7f4a_7c15)
    }
    fn held_at_equilibrium(&self) -> Vec<usize> {
        let na = self.a.state_dim();
        let mut held = self.a.held_at_equilibrium();
        held.extend(self.b.held_at_equilibrium().into_iter().map(|i| i + na));
        held
    }
    fn port_state_support(&self, port: usize) -> Range<usize> {
        let name_range = &self.ports[port].range;
        let (sys, first) = self.input_map[name_range.start];
        // find the sub-port holding this input entry
        let (list, offset) = if sys == 0 {
            (self.a.ports(), 0)
        } else {
            (self.b.ports(), self.a.state_dim())
        };
        let k = list
            .iter()
            .position(|p| p.range.contains(&first))
            .unwrap_or(0);
        let s = if sys == 0 {
            self.a.port_state_support(k)
        } else {
            self.b.port_state_support(k)
        };
        s.start + offset..s.end + offset
    }
    fn flow<T: Real>(&self, x: &[T], u: &[T], xdot: &mut [T], y: &mut [T]) -> T {
        let na = self.a.state_dim();
        let (xa, xb) = x.split_at(na);
        let (da, db) = xdot.split_at_mut(na);
        // one pooled scratch for both systems' inputs and outputs; every input entry is
        // written below before the flows read it, and the flows write all outputs
        let (ia, ib) = (self.a.input_dim(), self.b.input_dim());
        T::with_scratch(2 * (ia + ib), |scratch| {
            let (ua, rest) = scratch.split_at_mut(ia);
            let (ya, rest) = rest.split_at_mut(ia);
            let (ub, yb) = rest.split_at_mut(ib);
            for &(k, i, len) in &self.a_inputs {
                ua[i..i + len].copy_from_slice(&u[k..k + len]);
            }
            for i in self.a_port.clone() {
                ua[i] = T::cst(0.0);
            }
            for &(k, i, len) in &self.b_inputs {
                ub[i..i + len].copy_from_slice(&u[k..k + len]);
            }
            // A's port output is state-only (checked): evaluate it with its port input at zero
            self.a.flow(xa, ua, da, ya);
            for (r, bi) in self.b_port.clone().enumerate() {
                let mut s = T::cst(0.0);
                for (c, ai) in self.a_port.clone().enumerate() {
                    if self.g[r][c] != 0.0 {
                        s += ya[ai].scale(self.g[r][c]);
                    }
                }
                ub[bi] = s;
            }
            let d_b = self.b.flow(xb, ub, db, yb);
            for (c, ai) in self.a_port.clone().enumerate() {
                let mut s = T::cst(0.0);
                for (r, bi) in self.b_port.clone().enumerate() {
                    if self.g[r][c] != 0.0 {
                        s -= yb[bi].scale(self.g[r][c]);
                    }
                }
                ua[ai] = s;
            }
            let d_a = self.a.flow(xa, ua, da, ya);
            for &(k, i, len) in &self.a_inputs {
                y[k..k + len].copy_from_slice(&ya[i..i + len]);
            }
            for &(k, i, len) in &self.b_inputs {
                y[k..k + len].copy_from_slice(&yb[i..i + len]);
            }
            d_a + d_b
        })
    }
}
