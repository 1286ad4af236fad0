//! Actuators: the piezo tube (paper Section III, eq. 29-33) and the fiber scanner it drives.

pub mod hysteresis_loop;
mod piezo;
mod scanner;

pub use piezo::{PiezoAxis, PiezoError, PiezoSystem, PiezoTube};
pub use scanner::FiberScanner;
pub use scanner::PIEZO_STATES;
