//! The command-line tests, one module per subject, linked once: each runs the release binary
//! (`CARGO_BIN_EXE_phrod`) as a user would.

mod animate;
mod argv;
mod browser;
mod cli;
mod fixtures;
mod house;
mod linear;
mod sweep;
