//! `phrod statics`: the large-deflection equilibrium under the [initial] loads.

use anyhow::Result;
use phrod::scenario::Scenario;

/// Print the tip pose at equilibrium.
pub fn run(scenario: &Scenario, json: bool) -> Result<()> {
    let phrod::analysis::Statics { shape, loads } = phrod::analysis::statics(scenario)?;
    let p = shape.tip_position();
    let r = shape.tip_frame();
    let rest = [0.0, 0.0, scenario.rod.length];
    let rotation: Vec<[f64; 3]> = (0..3).map(|i| [r[(i, 0)], r[(i, 1)], r[(i, 2)]]).collect();
    let angle = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0).acos();
    if json {
        let v = serde_json::json!({
            "tip_position_m": [p.x, p.y, p.z],
            "tip_displacement_m": [p.x - rest[0], p.y - rest[1], p.z - rest[2]],
            "tip_rotation": rotation,
            "tip_rotation_angle_rad": angle,
            "tip_force_n": loads.tip_force,
            "tip_moment_nm": loads.tip_moment,
            "gravity_m_s2": loads.gravity,
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: static equilibrium, {} cells",
            scenario.name, scenario.cells
        );
        println!("tip position (m): [{:.9e}, {:.9e}, {:.9e}]", p.x, p.y, p.z);
        println!("tip rotation angle: {angle:.6} rad");
        println!(
            "tip force (N): {:?}, tip moment (N m): {:?}",
            loads.tip_force, loads.tip_moment
        );
    }
    Ok(())
}
