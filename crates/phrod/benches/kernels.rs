//! `cargo bench -p phrod --bench kernels`: the building blocks of a time step of the fiber
//! scanner (the paper's fiber on its tube, 20 cells, dt = 1e-4 s) timed alone, each the
//! fastest mean of 20 batches (`phrod::kernels`; `phrod bench` reports the same beside its
//! full runs).

use phrod::scenario::Scenario;

const SCANNER: &str = r#"
[rod]
preset = "paper_fiber"
[rod.damping]
first_mode_damping_ratio = 0.005
[piezo]
preset = "paper"
[discretization]
cells = 20
[time]
dt_s = 1e-4
duration_s = 1e-4
[output]
shape_snapshots = 0
"#;

const CIRCLE: &str = include_str!("../../../examples/regulation/circle_50hz.toml");

fn main() {
    // (`cargo test --benches` runs this with --bench absent: a smoke run, not a timing)
    let scanner = Scenario::from_toml(SCANNER, "kernels").expect("the scanner case");
    let circle = Scenario::from_toml(CIRCLE, "circle").expect("the circle case");
    let kernels = phrod::kernels::kernels(&scanner, &circle).expect("the kernels");
    println!("{:>12}  operation", "us");
    for k in kernels {
        println!("{:>12.3}  {}", k.microseconds, k.operation);
    }
}
