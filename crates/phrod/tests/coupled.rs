//! The general interconnection of pH systems (`phrod::ph::Coupled`): power preservation is
//! checked when the coupling is built, the composite conserves energy, and a second rod plugs
//! into the tip of the first like a longer rod.

use phrod::actuator::{PiezoSystem, PiezoTube};
use phrod::integrate::ImplicitMidpoint;
use phrod::ph::{modal_analysis, Coupled, InterconnectionError, PortHamiltonian};
use phrod::rod::{Damping, RodBuilder, RodGrid};

fn rod(length: f64, cells: usize, damping: Damping) -> RodGrid {
    let r = RodBuilder::new()
        .length(length)
        .radius(0.5e-3)
        .youngs_modulus(200e9)
        .density(7800.0)
        .damping(damping)
        .build()
        .unwrap();
    RodGrid::new(r, cells).unwrap()
}

fn identity(n: usize) -> Vec<Vec<f64>> {
    (0..n)
        .map(|i| (0..n).map(|j| if i == j { 1.0 } else { 0.0 }).collect())
        .collect()
}

#[test]
fn a_coupling_that_creates_energy_is_rejected_by_port_name() {
    let piezo = PiezoSystem::new(PiezoTube::paper()).unwrap();
    let r = rod(0.1, 5, Damping::NONE);
    let mut g = vec![vec![0.0; 2]; 6];
    g[0][0] = 1.0;
    g[1][1] = 1.0;
    // the return path must be -G^T; +G^T would feed power in at every instant
    let plus: Vec<Vec<f64>> = (0..2).map(|i| (0..6).map(|j| g[j][i]).collect()).collect();
    let e = Coupled::new(piezo.clone(), 1, r.clone(), 0, g.clone(), Some(plus)).unwrap_err();
    assert!(matches!(e, InterconnectionError::NotPowerPreserving { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("`force`") && msg.contains("`clamp`") && msg.contains("not power-preserving"),
        "{msg}"
    );
    let minus: Vec<Vec<f64>> = (0..2).map(|i| (0..6).map(|j| -g[j][i]).collect()).collect();
    assert!(Coupled::new(piezo.clone(), 1, r.clone(), 0, g.clone(), Some(minus)).is_ok());
    // wrong sizes
    let e = Coupled::new(piezo.clone(), 1, r.clone(), 0, vec![vec![1.0; 2]; 3], None).unwrap_err();
    assert!(e.to_string().contains("expected 6 x 2"), "{e}");
    // a port that does not exist
    let e = Coupled::new(piezo, 7, r, 0, g, None).unwrap_err();
    assert!(e.to_string().contains("no port number 7"), "{e}");
}

/// The clamp output of a damped rod contains the viscous force, which depends on the clamp
/// velocity: using it as the driving side would be an algebraic loop.
#[test]
fn a_port_with_feedthrough_cannot_drive() {
    let damped = rod(
        0.1,
        5,
        Damping {
            shear_extension: [1e-3; 3],
            bending_torsion: [1e-6; 3],
            air_drag: 0.0,
        },
    );
    let other = rod(0.1, 5, Damping::NONE);
    let e = Coupled::new(damped, 0, other, 1, identity(6), None).unwrap_err();
    assert!(matches!(e, InterconnectionError::Feedthrough { .. }), "{e}");
}

/// Two rods of length L/2 joined tip to clamp (the tip velocity of the first drives the clamp
/// of the second; the clamp force of the second loads the tip of the first, both in the common
/// local frame at the joint) behave like one rod of length L. The joint has no mass of its own
/// (the clamp node is a boundary node), so the composite misses about half a cell of mass
/// there: the first frequency differs by O(h), 0.6 % at 20 + 20 cells, and the difference
/// halves when the cells double. The undamped composite conserves energy over 2000 steps.
#[test]
fn two_half_rods_behave_like_one_rod() {
    let l = 0.4;
    let mut diffs = Vec::new();
    for n in [20, 40] {
        let whole = rod(l, 2 * n, Damping::NONE);
        let f_whole = modal_analysis(&whole, &whole.rest_state(), &whole.zero_input(), false)
            .unwrap()[0]
            .frequency_hz;
        let chain = Coupled::new(
            rod(l / 2.0, n, Damping::NONE),
            1,
            rod(l / 2.0, n, Damping::NONE),
            0,
            identity(6),
            None,
        )
        .unwrap();
        let f_chain = modal_analysis(
            &chain,
            &vec![0.0; chain.state_dim()],
            &vec![0.0; chain.input_dim()],
            false,
        )
        .unwrap()[0]
            .frequency_hz;
        let d = (f_chain - f_whole).abs() / f_whole;
        println!(
            "{n} + {n} cells: one rod {f_whole:.5} Hz, two half rods {f_chain:.5} Hz ({d:.2e})"
        );
        diffs.push(d);
    }
    assert!(diffs[0] < 1e-2);
    let ratio = diffs[0] / diffs[1];
    assert!(
        (1.8..=2.2).contains(&ratio),
        "first-order joint: ratio {ratio}"
    );
    let chain = Coupled::new(
        rod(l / 2.0, 20, Damping::NONE),
        1,
        rod(l / 2.0, 20, Damping::NONE),
        0,
        identity(6),
        None,
    )
    .unwrap();
    let x0 = vec![0.0; chain.state_dim()];
    let u0 = vec![0.0; chain.input_dim()];
    // energy of the coupled undamped chain, from a bent state (curvature in both halves)
    let mut x = x0.clone();
    let na = chain.first().state_dim();
    for k in 0..20 {
        x[12 * k + 4] = 0.05;
        x[na + 12 * k + 4] = 0.05;
    }
    let h0 = chain.energy(&x);
    let mut solver = ImplicitMidpoint::default();
    for i in 0..2000 {
        solver
            .step(&chain, i as f64 * 1e-4, &mut x, &u0, 1e-4)
            .unwrap();
    }
    let drift = (chain.energy(&x) - h0).abs() / h0;
    println!("energy drift {drift:.2e}");
    assert!(drift < 1e-9);
}
