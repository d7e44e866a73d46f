//! Layer 1, input: the scenario as the user writes it and as it is validated, the attacks it
//! declares, and the tertiary level's inputs. Imports from the base layer only.

pub mod attack;
pub mod fit;
pub mod generation;
pub mod ptch;
pub mod scenario;
pub mod selection;
