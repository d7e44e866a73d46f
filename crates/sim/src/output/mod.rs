//! Layer 2, output: what a run reports, one typed schema per output. Imports from the input
//! and base layers.

pub mod metrics;
pub mod series;
pub mod summary;
pub mod table;
