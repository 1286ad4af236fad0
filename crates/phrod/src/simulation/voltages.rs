//! The voltages of a step, named from the command to the tube.

/// The voltages of one step, held over it (their value at its midpoint), V: each stage from
/// the command to the tube, evaluated once when the step's input is assembled.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepVoltages {
    /// What was asked for: the schedule's signals, the controller's command or the program's
    /// `set_voltage`, before the amplifier.
    pub commanded: [f64; 2],
    /// After the amplifier's gain and saturation.
    pub applied: [f64; 2],
    /// At the tube's electrodes: the applied ones after the `[compensation]` feedforward
    /// (clipped again), the applied ones without it.
    pub at_tube: [f64; 2],
}
