//! Nothing: the tests in `tests/` load phrod's FMUs with fmu-runner (docs/fmu.md).
