//! The scenario's electrical data as a `sdmg-grid` network: one terminal per DER, in the
//! scenario's DER order, then one per attacker's device on a bus.

use crate::scenario::Scenario;
use sdmg_grid::{GridError, Network, NetworkBuilder};

/// Builds the network: buses with their capacitance, lines, loads as the constant
/// resistances `v_ref²/P` [Ω], and terminal `u` at the bus of DER `u`.
pub fn build(scenario: &Scenario) -> Result<Network, GridError> {
    build_with(scenario, &[])
}

/// [`build`], with one more terminal on each of `devices` (bus indices) after the DERs': the
/// attackers' devices on the bus ([`crate::attack::Attack::bus`]).
pub fn build_with(scenario: &Scenario, devices: &[usize]) -> Result<Network, GridError> {
    let mut nb = NetworkBuilder::new();
    for bus in &scenario.grid.buses {
        nb.add_bus(bus.capacitance);
    }
    for line in &scenario.grid.lines {
        nb.add_line(line.from, line.to, line.resistance, line.inductance);
    }
    for load in &scenario.loads {
        nb.add_load(load.bus, load_resistance(scenario, load.power));
    }
    for der in &scenario.ders {
        nb.add_terminal(der.bus);
    }
    for &bus in devices {
        nb.add_terminal(bus);
    }
    nb.build()
}

/// R = v_ref²/P [Ω], the constant resistance that draws `power` [W] at v_ref.
pub fn load_resistance(scenario: &Scenario, power: f64) -> f64 {
    scenario.grid.v_ref * scenario.grid.v_ref / power
}
