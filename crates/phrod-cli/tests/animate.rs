//! `phrod animate`: a GIF of a run's snapshots, and a clear error for a run without them.

use crate::fixtures::edit;
use std::process::Command;

fn phrod() -> Command {
    Command::new(env!("CARGO_BIN_EXE_phrod"))
}

const SCENARIO: &str = r#"
[rod]
preset = "paper_fiber"
[discretization]
cells = 6
[time]
duration_s = 0.02
dt_s = 1e-4
[initial]
tip_displacement_m = [10e-6, 5e-6, 0.0]
[output]
record_every = 5
shape_snapshots = 12
"#;

#[test]
fn animate_writes_one_gif_frame_per_snapshot() {
    let dir = std::env::temp_dir().join(format!("phrod-animate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s.toml"), SCENARIO).unwrap();
    let run = |text: &str, out: &str| {
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let o = phrod()
            .args(["run", "--no-plots", "-q", "--out"])
            .arg(dir.join(out))
            .arg(dir.join("s.toml"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(SCENARIO, "run");
    let o = phrod()
        .args(["animate", "-q"])
        .arg(dir.join("run"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("jerky"), "{err}");
    let gif = std::fs::read(dir.join("run/animation.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a"));
    // one graphic control extension (0x21 0xF9) per frame
    let frames = gif.windows(2).filter(|w| w == &[0x21, 0xF9]).count();
    assert!(frames >= 12, "{frames} frames");
    // a run without snapshots is one clear line
    run(&edit(SCENARIO, &[("output.shape_snapshots", "0")]), "bare");
    let o = phrod()
        .arg("animate")
        .arg(dir.join("bare"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("shape_snapshots") && err.trim().lines().count() == 1,
        "{err}"
    );
}
