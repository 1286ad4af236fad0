//! The integration tests of the library, one module per subject, linked once (fixtures in
//! `common`). Run one subject with `cargo test --release -p phrod --test tests SUBJECT::`.

mod common;

mod behaviour;
mod control;
mod coupled;
mod docs;
mod edges;
mod energy;
mod fuzz;
mod gauss;
mod hysteresis;
mod identify;
mod imaging;
mod linear;
mod margins;
mod mixed;
mod modes;
mod newton;
mod overrides;
mod piezo;
mod reduced;
mod regulation;
mod robustness;
mod scanning;
mod segments;
mod simulation;
mod statics;
mod structure;
mod sweep;
mod time_step;
