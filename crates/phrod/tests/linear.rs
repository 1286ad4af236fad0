//! The linearized plant against the nonlinear model it comes from: the conjugate outputs
//! y = G^T Q x and the dissipated power x^T Q R Q x equal the model's own at small states, R
//! is positive semi-definite, and the Bode plot of (A, B, C, D) is that of `analysis::bode`.

use faer::linalg::solvers::Solve;
use faer::Mat;
use phrod::linear::linearize;
use phrod::ph::PortHamiltonian;
use phrod::scenario::{Plant, Scenario};

const SCANNER: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.01
[discretization]
cells = 8
[piezo]
preset = "paper"
amplifier_gain = 20.0
"#;

fn scenario() -> Scenario {
    Scenario::from_toml(SCANNER, "t").unwrap()
}

/// A small pseudo-random state (about `scale` in the energy norm per entry).
fn small_state(q: &[f64], scale: f64) -> Vec<f64> {
    q.iter()
        .enumerate()
        .map(|(i, qi)| scale * (((i * 7919 + 13) % 97) as f64 / 97.0 - 0.5) / qi.sqrt())
        .collect()
}

#[test]
fn outputs_and_dissipation_match_the_nonlinear_model_to_first_and_second_order() {
    let s = scenario();
    let lin = linearize(&s, false).unwrap();
    let Plant::Scanner(sys) = s.plant() else {
        panic!()
    };
    let n = lin.q.len();
    let u = sys.zero_input();
    for scale in [1e-6, 1e-8] {
        let x = small_state(&lin.q, scale);
        let mut xdot = vec![0.0; n];
        let mut y = vec![0.0; u.len()];
        let dissipation = sys.flow(&x, &u, &mut xdot, &mut y);
        // y = G^T Q x, to first order in x
        let e: Vec<f64> = x.iter().zip(&lin.q).map(|(a, q)| a * q).collect();
        let y_lin: Vec<f64> = (0..u.len())
            .map(|k| (0..n).map(|i| lin.g[(i, k)] * e[i]).sum())
            .collect();
        let ymax = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = y
            .iter()
            .zip(&y_lin)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            ymax > 0.0 && err <= 1e-6 * ymax,
            "scale {scale}: y error {err:e} of {ymax:e}"
        );
        // D = e^T R e, to second order
        let d_lin: f64 = (0..n)
            .map(|i| e[i] * (0..n).map(|k| lin.r[(i, k)] * e[k]).sum::<f64>())
            .sum();
        assert!(d_lin > 0.0);
        assert!(
            (dissipation / d_lin - 1.0).abs() < 1e-6,
            "scale {scale}: dissipation {dissipation:e} against {d_lin:e}"
        );
    }
    let check = lin.check().unwrap();
    assert!(check.skew_error < 1e-14, "{check:?}");
    assert!(check.r_min_over_max_eigenvalue > -1e-12, "{check:?}");
    assert!(check.q_min > 0.0);
    assert_eq!(lin.states.len(), n);
    assert_eq!(lin.states[4].name, "v1_1");
    assert_eq!(lin.outputs[0].name, "tip_x");
}

/// C (i w I - A)^-1 B by a dense complex solve in real form.
fn response(lin: &phrod::linear::Linearization, w: f64, input: usize, output: usize) -> f64 {
    let n = lin.q.len();
    let m = Mat::from_fn(2 * n, 2 * n, |i, k| {
        let (bi, bk) = (i / n, k / n);
        let (ii, kk) = (i % n, k % n);
        match (bi, bk) {
            (0, 0) | (1, 1) => -lin.a[(ii, kk)],
            (0, 1) => {
                if ii == kk {
                    -w
                } else {
                    0.0
                }
            }
            _ => {
                if ii == kk {
                    w
                } else {
                    0.0
                }
            }
        }
    });
    let rhs = Mat::from_fn(2 * n, 1, |i, _| if i < n { lin.b[(i, input)] } else { 0.0 });
    let z = m.partial_piv_lu().solve(&rhs);
    let re: f64 = (0..n).map(|i| lin.c[(output, i)] * z[(i, 0)]).sum();
    let im: f64 = (0..n).map(|i| lin.c[(output, i)] * z[(n + i, 0)]).sum();
    re.hypot(im)
}

#[test]
fn the_bode_plot_of_a_b_c_d_is_phrods_own() {
    let s = scenario();
    let lin = linearize(&s, false).unwrap();
    let bode = phrod::analysis::bode(&s, 10.0, 3000.0, 12).unwrap();
    for (k, f) in bode.frequencies_hz.iter().enumerate() {
        let w = 2.0 * std::f64::consts::PI * f;
        for axis in 0..2 {
            let tip = response(&lin, w, axis, axis);
            let tube = response(&lin, w, axis, 2 + axis);
            let (bt, bp) = (bode.tip[axis][k].magnitude, bode.piezo[axis][k].magnitude);
            assert!(
                (tip / bt - 1.0).abs() < 1e-8,
                "{f} Hz tip: {tip:e} vs {bt:e}"
            );
            assert!(
                (tube / bp - 1.0).abs() < 1e-8,
                "{f} Hz tube: {tube:e} vs {bp:e}"
            );
        }
    }
}

#[test]
fn a_preloaded_rod_linearizes_about_its_equilibrium() {
    let s = Scenario::from_toml(
        r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 8
[initial]
tip_force_n = [2e-3, 0.0, 0.0]
"#,
        "t",
    )
    .unwrap();
    let rest = linearize(&s, false).unwrap();
    let pre = linearize(&s, true).unwrap();
    assert_eq!(pre.about, "preload");
    // undamped: R = 0 about rest (to the round-off of A / Q against J); the preload changes
    // the stiffness (A), not the skewness
    let largest = |m: &Mat<f64>| {
        (0..m.nrows())
            .flat_map(|i| (0..m.ncols()).map(move |k| (i, k)))
            .fold(0.0f64, |acc, (i, k)| acc.max(m[(i, k)].abs()))
    };
    assert!(largest(&rest.r) <= 1e-14 * largest(&rest.j));
    let n = rest.q.len();
    let da = (0..n)
        .flat_map(|i| (0..n).map(move |k| (i, k)))
        .fold(0.0f64, |m, (i, k)| {
            m.max((pre.a[(i, k)] - rest.a[(i, k)]).abs())
        });
    assert!(da > 0.0);
    assert!(pre.check().unwrap().skew_error < 1e-14);
    // too many cells is a clear error
    let big = Scenario::from_toml(
        "[rod]\npreset = \"paper_fiber\"\n[discretization]\ncells = 200\n",
        "t",
    )
    .unwrap();
    let e = linearize(&big, false).unwrap_err().to_string();
    assert!(e.contains("150 cells"), "{e}");
}
