//! One module per subcommand.

pub mod animate;
pub mod bench;
pub mod bode;
pub mod drive;
pub mod fmu;
pub mod identify;
pub mod linearize;
pub mod margins;
pub mod modes;
pub mod reproduce;
pub mod run;
pub mod statics;
pub mod sweep;
