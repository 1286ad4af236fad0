//! Actuators: the piezo tube (paper Section III, eq. 29-33) and the fiber scanner it drives.

mod compensation;
pub mod hysteresis;
pub mod hysteresis_loop;
mod piezo;
mod scanner;

pub use compensation::Compensator;
pub use hysteresis::{Creep, ElementError, Hysteresis};
pub use piezo::{PiezoAxis, PiezoError, PiezoSystem, PiezoTube};
pub use scanner::FiberScanner;
