//! The variables of an exported co-simulation unit: one table, read by the model description
//! and by the instance, so that a value reference means the same in both.

/// What a variable is to the importer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set before initialization; changes the scenario as `--set key=value` would.
    Parameter,
    /// Set between communication steps, held over the next step (zero-order hold).
    Input,
    /// Read after a step.
    Output,
}

/// The quantity a variable stands for; the index is the component (x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Commanded voltage, before the amplifier (input of an open-loop unit), V.
    Command(usize),
    /// Dead-load force at the tip, global frame, N (added to the scenario's loads).
    TipForce(usize),
    /// Force on the tube's tip, N (added to the scenario's disturbances).
    TubeForce(usize),
    /// Tip position, global frame, m.
    TipPosition(usize),
    /// Tip displacement from the rest position, m.
    TipDisplacement(usize),
    /// Tip velocity, global frame, m/s.
    TipVelocity(usize),
    /// Tube tip position, m.
    TubePosition(usize),
    /// Tube tip velocity, m/s.
    TubeVelocity(usize),
    /// Applied voltage over the last step (after amplifier and saturation), V.
    Applied(usize),
    /// Voltage at the tube over the last step (after the feedforward, if any), V.
    AtTube(usize),
    /// Stored energy H, J.
    Stored,
    /// Dissipated energy since t = 0, J.
    Dissipated,
    /// Energy supplied through every port since t = 0, J.
    Supplied,
    /// Energy balance error H - H0 + D - S, J.
    BalanceError,
    /// Newton iterations of the last internal step.
    NewtonIterations,
    /// Newton residual of the last internal step, sqrt(J).
    NewtonResidual,
    /// The internal time step (`time.dt_s`), s.
    TimeStep,
    /// The amplifier's gain (`piezo.amplifier_gain`), V/V.
    AmplifierGain,
}

/// One variable of the unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Variable {
    /// Value reference, the importer's handle.
    pub reference: u32,
    /// Name in the model description.
    pub name: &'static str,
    /// What it is to the importer.
    pub causality: Causality,
    /// Unit (one of [`UNITS`]), or "" for a count.
    pub unit: &'static str,
    /// One line for the model description.
    pub description: &'static str,
    /// The quantity behind it.
    pub quantity: Quantity,
}

impl Variable {
    /// The scenario key a parameter changes, as `--set` names it.
    pub fn key(&self) -> Option<&'static str> {
        match self.quantity {
            Quantity::TimeStep => Some("time.dt_s"),
            Quantity::AmplifierGain => Some("piezo.amplifier_gain"),
            _ => None,
        }
    }
}

/// The units of the variables with their SI base-unit exponents (kg, m, s, A).
pub const UNITS: [(&str, [i32; 4]); 6] = [
    ("m", [0, 1, 0, 0]),
    ("m/s", [0, 1, -1, 0]),
    ("s", [0, 0, 1, 0]),
    ("N", [1, 1, -2, 0]),
    ("J", [1, 2, -2, 0]),
    ("V", [1, 2, -3, -1]),
];

use Causality::{Input, Output, Parameter};
use Quantity as Q;

const fn var(
    reference: u32,
    name: &'static str,
    causality: Causality,
    unit: &'static str,
    description: &'static str,
    quantity: Quantity,
) -> Variable {
    Variable {
        reference,
        name,
        causality,
        unit,
        description,
        quantity,
    }
}

/// Every variable a unit can have, in the order of the model description.
pub const ALL: [Variable; 32] = [
    var(
        1,
        "voltage_x",
        Input,
        "V",
        "commanded voltage x (before the amplifier)",
        Q::Command(0),
    ),
    var(
        2,
        "voltage_y",
        Input,
        "V",
        "commanded voltage y (before the amplifier)",
        Q::Command(1),
    ),
    var(
        3,
        "tip_force_x",
        Input,
        "N",
        "force at the tip x, global frame",
        Q::TipForce(0),
    ),
    var(
        4,
        "tip_force_y",
        Input,
        "N",
        "force at the tip y, global frame",
        Q::TipForce(1),
    ),
    var(
        5,
        "tip_force_z",
        Input,
        "N",
        "force at the tip z, global frame",
        Q::TipForce(2),
    ),
    var(
        6,
        "tube_force_x",
        Input,
        "N",
        "force on the tube's tip x",
        Q::TubeForce(0),
    ),
    var(
        7,
        "tube_force_y",
        Input,
        "N",
        "force on the tube's tip y",
        Q::TubeForce(1),
    ),
    var(
        10,
        "tip_x",
        Output,
        "m",
        "tip position x, global frame",
        Q::TipPosition(0),
    ),
    var(
        11,
        "tip_y",
        Output,
        "m",
        "tip position y, global frame",
        Q::TipPosition(1),
    ),
    var(
        12,
        "tip_z",
        Output,
        "m",
        "tip position z, global frame",
        Q::TipPosition(2),
    ),
    var(
        13,
        "tip_dx",
        Output,
        "m",
        "tip displacement x from rest",
        Q::TipDisplacement(0),
    ),
    var(
        14,
        "tip_dy",
        Output,
        "m",
        "tip displacement y from rest",
        Q::TipDisplacement(1),
    ),
    var(
        15,
        "tip_dz",
        Output,
        "m",
        "tip displacement z from rest",
        Q::TipDisplacement(2),
    ),
    var(
        16,
        "tip_vx",
        Output,
        "m/s",
        "tip velocity x, global frame",
        Q::TipVelocity(0),
    ),
    var(
        17,
        "tip_vy",
        Output,
        "m/s",
        "tip velocity y, global frame",
        Q::TipVelocity(1),
    ),
    var(
        18,
        "tip_vz",
        Output,
        "m/s",
        "tip velocity z, global frame",
        Q::TipVelocity(2),
    ),
    var(
        19,
        "tube_x",
        Output,
        "m",
        "tube tip position x",
        Q::TubePosition(0),
    ),
    var(
        20,
        "tube_y",
        Output,
        "m",
        "tube tip position y",
        Q::TubePosition(1),
    ),
    var(
        21,
        "tube_vx",
        Output,
        "m/s",
        "tube tip velocity x",
        Q::TubeVelocity(0),
    ),
    var(
        22,
        "tube_vy",
        Output,
        "m/s",
        "tube tip velocity y",
        Q::TubeVelocity(1),
    ),
    var(
        23,
        "applied_voltage_x",
        Output,
        "V",
        "applied voltage x over the last step",
        Q::Applied(0),
    ),
    var(
        24,
        "applied_voltage_y",
        Output,
        "V",
        "applied voltage y over the last step",
        Q::Applied(1),
    ),
    var(
        25,
        "tube_voltage_x",
        Output,
        "V",
        "voltage at the tube x over the last step",
        Q::AtTube(0),
    ),
    var(
        26,
        "tube_voltage_y",
        Output,
        "V",
        "voltage at the tube y over the last step",
        Q::AtTube(1),
    ),
    var(
        27,
        "energy_stored",
        Output,
        "J",
        "stored energy H",
        Q::Stored,
    ),
    var(
        28,
        "energy_dissipated",
        Output,
        "J",
        "energy dissipated since t = 0",
        Q::Dissipated,
    ),
    var(
        29,
        "energy_supplied",
        Output,
        "J",
        "energy supplied by every port since t = 0",
        Q::Supplied,
    ),
    var(
        30,
        "energy_balance_error",
        Output,
        "J",
        "H - H0 + D - S",
        Q::BalanceError,
    ),
    var(
        31,
        "newton_iterations",
        Output,
        "",
        "Newton iterations of the last internal step",
        Q::NewtonIterations,
    ),
    var(
        32,
        "newton_residual",
        Output,
        "",
        "Newton residual of the last internal step, sqrt(J)",
        Q::NewtonResidual,
    ),
    var(
        40,
        "dt",
        Parameter,
        "s",
        "internal time step (time.dt_s)",
        Q::TimeStep,
    ),
    var(
        41,
        "amplifier_gain",
        Parameter,
        "",
        "amplifier gain, V/V (piezo.amplifier_gain)",
        Q::AmplifierGain,
    ),
];

/// The shape of the unit: which variables it has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// The scenario drives a tube (`[piezo]`): tube outputs, voltages, the gain.
    pub tube: bool,
    /// The importer sets the commanded voltages (the scenario's law, if any, is not run).
    pub open_loop: bool,
}

impl Layout {
    /// The variables of a unit of this layout, in the order of the model description.
    pub fn variables(&self) -> Vec<Variable> {
        ALL.iter()
            .filter(|v| self.has(v.quantity))
            .copied()
            .collect()
    }
    /// Whether a unit of this layout has a variable of quantity `q`.
    pub fn has(&self, q: Quantity) -> bool {
        match q {
            Q::Command(_) => self.tube && self.open_loop,
            Q::TubeForce(_)
            | Q::TubePosition(_)
            | Q::TubeVelocity(_)
            | Q::Applied(_)
            | Q::AtTube(_)
            | Q::AmplifierGain => self.tube,
            _ => true,
        }
    }
}
