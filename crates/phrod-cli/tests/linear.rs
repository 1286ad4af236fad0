//! `phrod linearize` and `phrod margins` as a user meets them: the files, the JSON, and one
//! clear error line for a scenario they cannot take.

use std::path::PathBuf;
use std::process::Command;

fn phrod() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phrod"))
}

fn example(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../examples")
        .join(rel)
}

#[test]
fn linearize_writes_npz_mat_and_json() {
    let out = std::env::temp_dir().join(format!("phrod-linearize-{}", std::process::id()));
    let o = phrod()
        .args([
            "linearize",
            "-q",
            "--set",
            "discretization.cells=6",
            "--out",
        ])
        .arg(&out)
        .arg(example("paper/fig05_release_60V.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "linearization.npz",
        "linearization.mat",
        "linearization.json",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("linearization.json")).unwrap())
            .unwrap();
    let n = 4 + 12 * 6;
    assert_eq!(v["A"].as_array().unwrap().len(), n);
    assert_eq!(v["B"][0].as_array().unwrap().len(), 2);
    assert_eq!(v["outputs"][0]["name"], "tip_x");
    assert!(v["structure"]["skew_error"].as_f64().unwrap() < 1e-14);
    // the .mat header and the .npz magic
    let mat = std::fs::read(out.join("linearization.mat")).unwrap();
    assert!(mat.starts_with(b"MATLAB 5.0 MAT-file"));
    assert_eq!(&mat[126..128], b"IM");
    let npz = std::fs::read(out.join("linearization.npz")).unwrap();
    assert!(npz.starts_with(b"PK"));
}

#[test]
fn margins_report_the_stability_limit() {
    let o = phrod()
        .args(["margins", "--json", "--set", "discretization.cells=8"])
        .arg(example("paper/fig14_ktilde_2000.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["loop"]["stable"], true);
    let limit = v["stability_limit_k_tilde_n_per_m"].as_f64().unwrap();
    assert!((5.0..15.0).contains(&limit), "{limit}");
    assert_eq!(v["locus"].as_array().unwrap().len(), 25);
}

/// `phrod margins --uncertainty` on the robustness studies' nominal scenario (8 cells, a
/// box of K and k_f errors): the JSON holds every point, the worst named, and with --out the
/// stable-region picture; the integral law holds over the box. Without the table: one line.
#[test]
fn margins_check_the_design_under_uncertainty() {
    let out = std::env::temp_dir().join(format!("phrod-uncertainty-{}", std::process::id()));
    let o = phrod()
        .args(["margins", "--json", "--uncertainty", "-q"])
        .args(["--set", "discretization.cells=8"])
        .args(["--set", "control.uncertainty.random_points=2"])
        .args(["--set", "control.uncertainty.mass=0.0"])
        .args(["--set", "control.uncertainty.damping=0.0"])
        .args(["--set", "control.uncertainty.youngs_modulus=0.0"])
        .args(["--set", "control.uncertainty.damping_ratio=0.0"])
        .arg("--out")
        .arg(&out)
        .arg(example("sweep/robust_nominal.toml"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let report = &v["uncertainty"]["report"];
    assert_eq!(report["points"].as_array().unwrap().len(), 1 + 4 + 2);
    assert_eq!(report["robustly_stable"], true);
    assert_eq!(
        v["uncertainty"]["stable_region"]["spectral_radius"]
            .as_array()
            .unwrap()
            .len(),
        21
    );
    assert!(out.join("stable_region.png").is_file());
    assert!(out.join("margins.json").is_file());
    let o = phrod()
        .args(["margins", "--uncertainty"])
        .arg(example("paper/fig12_setpoint_2d.toml"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("control.uncertainty") && err.lines().count() == 1,
        "{err}"
    );
}

#[test]
fn margins_and_linearize_refuse_what_they_cannot_take() {
    for (args, needle) in [
        (
            vec!["margins", "fiber_release.toml"],
            "margins need a [control] table",
        ),
        (
            vec!["margins", "paper/fig05_release_60V.toml"],
            "margins need a [control] table",
        ),
        (
            vec![
                "linearize",
                "fiber_release.toml",
                "--set",
                "discretization.cells=200",
            ],
            "150 cells",
        ),
        (
            vec!["linearize", "reduced/spiral_3_modes.toml", "--preloaded"],
            "no preloaded operating point",
        ),
        // the loop's analysis at the largest grid took 242 s, at 64 samples of delay 26 s
        (
            vec![
                "margins",
                "paper/fig14_ktilde_2000.toml",
                "--set",
                "discretization.cells=150",
            ],
            "discretization.cells = 150: the sampled loop's analysis (margins, the design check) takes at most 48",
        ),
        (
            vec![
                "margins",
                "paper/fig14_ktilde_2000.toml",
                "--set",
                "control.delay_samples=64",
            ],
            "control.delay_samples = 64: the sampled loop's analysis (margins, the design check) takes at most 32",
        ),
    ] {
        let mut cmd = phrod();
        cmd.arg(args[0]).arg(example(args[1])).args(&args[2..]);
        cmd.args([
            "--out",
            &std::env::temp_dir()
                .join("phrod-refuse")
                .display()
                .to_string(),
        ]);
        let o = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(
            err.contains(needle) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}
