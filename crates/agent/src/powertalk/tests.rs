//! The power-talk receiver's fuzz target, a unit test because the frame checks it calls are
//! the crate's own; the statistical and end-to-end tests of the power-talk blocks on synthetic
//! bus waveforms are integration tests (`tests/powertalk_*.rs`).

mod fuzz;
