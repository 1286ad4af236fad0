//! `phrod statics`: the large-deflection equilibrium under the [initial] loads.

use anyhow::Result;
use phrod::scenario::Scenario;

/// Print the tip pose at equilibrium.
pub fn run(scenario: &Scenario, json: bool) -> Result<()> {
    let statics = phrod::analysis::statics(scenario)?;
    let brief = phrod::analysis::StaticsSummary::new(scenario, &statics);
    let (p, angle, loads) = (
        brief.tip_position_m,
        brief.tip_rotation_angle_rad,
        statics.loads,
    );
    if json {
        println!("{}", serde_json::to_string_pretty(&brief)?);
    } else {
        println!(
            "{}: static equilibrium, {} cells",
            scenario.name, scenario.cells
        );
        println!(
            "tip position (m): [{:.9e}, {:.9e}, {:.9e}]",
            p[0], p[1], p[2]
        );
        println!("tip rotation angle: {angle:.6} rad");
        println!(
            "tip force (N): {:?}, tip moment (N m): {:?}",
            loads.tip_force, loads.tip_moment
        );
    }
    Ok(())
}
