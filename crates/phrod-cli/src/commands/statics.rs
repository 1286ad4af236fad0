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
        crate::ui::outln!("{}", serde_json::to_string_pretty(&brief)?);
    } else {
        crate::ui::outln!(
            "{}: static equilibrium, {} cells",
            scenario.name(),
            scenario.cells()
        );
        crate::ui::outln!(
            "tip position (m): [{:.9e}, {:.9e}, {:.9e}]",
            p[0],
            p[1],
            p[2]
        );
        crate::ui::outln!("tip rotation angle: {angle:.6} rad");
        crate::ui::outln!(
            "tip force (N): {:?}, tip moment (N m): {:?}",
            loads.tip_force,
            loads.tip_moment
        );
    }
    Ok(())
}
