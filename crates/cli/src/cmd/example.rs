//! `sdmg example`: the embedded case study, ready to copy and edit.

use crate::error::Result;

pub fn run() -> Result<()> {
    print!("{}", sdmg_sim::scenario::CASE_STUDY);
    Ok(())
}
