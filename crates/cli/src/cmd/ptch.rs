//! `sdmg ptch`: dimensioning of the power-talk channel.

use super::{load_scenario, print_json};
use crate::error::{CliError, Result};
use sdmg_agent::powertalk::dimensioning::{Ptch, PtchParams, dimension, dimension_layout};
use sdmg_sim::scenario::Scenario;
use serde_json::json;
use std::path::PathBuf;

/// Flags override the values taken from `--scenario`; without a scenario the defaults are
/// the paper's (U = 9 DERs in a full mesh, Table II).
#[derive(clap::Args, Debug)]
pub struct Args {
    /// U, number of DERs [default: 9, or the scenario's online DERs]
    #[arg(long, value_name = "U")]
    ders: Option<usize>,
    /// e, number of wireless-graph edges [default: 36, a full mesh of 9, or the scenario's graph]
    #[arg(long, value_name = "E")]
    edges: Option<usize>,
    /// p*_c, target probability of a collision-free contention phase [default: 0.8]
    #[arg(long, value_name = "P")]
    target_pc: Option<f64>,
    /// σ_s, CSMA virtual slot [s] [default: 0.003]
    #[arg(long, value_name = "S")]
    slot: Option<f64>,
    /// b, bits per frame [default: 8]
    #[arg(long, value_name = "B")]
    bits: Option<u32>,
    /// T^pt, symbol period [s] [default: 0.01]
    #[arg(long, value_name = "S")]
    symbol: Option<f64>,
    /// τ, guard time [s] [default: 0.0028]
    #[arg(long, value_name = "S")]
    guard: Option<f64>,
    /// Take U and e from the scenario's DERs and wireless graph, the rest from its [powertalk]
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of the readable summary
    #[arg(long)]
    json: bool,
}

/// The channel parameters of a scenario: its online DERs, their unit-disk wireless graph and
/// its `[powertalk]` section.
pub fn params_of(scenario: &Scenario) -> PtchParams {
    let online: Vec<[f64; 2]> = scenario
        .ders
        .iter()
        .filter(|d| d.online)
        .map(|d| d.position)
        .collect();
    let pt = &scenario.powertalk;
    PtchParams {
        ders: online.len(),
        edges: sdmg_sim::wireless::unit_disk_links(&online, scenario.wireless.range).len(),
        target_pc: pt.target_pc,
        slot: pt.slot,
        bits: pt.bits,
        symbol: pt.symbol,
        guard: pt.guard,
    }
}

pub fn run(args: &Args) -> Result<()> {
    let base = match &args.scenario {
        Some(path) => params_of(&load_scenario(path)?),
        None => PtchParams::PAPER,
    };
    let p = PtchParams {
        ders: args.ders.unwrap_or(base.ders),
        edges: args.edges.unwrap_or(base.edges),
        target_pc: args.target_pc.unwrap_or(base.target_pc),
        slot: args.slot.unwrap_or(base.slot),
        bits: args.bits.unwrap_or(base.bits),
        symbol: args.symbol.unwrap_or(base.symbol),
        guard: args.guard.unwrap_or(base.guard),
    };
    let d = dimension(&p).map_err(CliError::input)?;
    if args.json {
        print_json(&to_json(&d))
    } else {
        print!("{}", describe(&p, &d));
        print!("{}", describe_layout(&p)?);
        Ok(())
    }
}

/// The same channel with the frames sdmg actually sends: what the integrity checks cost.
pub fn describe_layout(p: &PtchParams) -> Result<String> {
    let l = dimension_layout(p).map_err(CliError::input)?;
    Ok(format!(
        "With sdmg's frames ({fb}-symbol contention frames: preamble, id, capacity, CRC-8; \
         token messages: link bitmap, digest, CRC-8):\n\
         \x20 one transmission       T^dt    = {tdt:.4} s\n\
         \x20 contention (CSMA)      T^c     = {tc:.4} s\n\
         \x20 contention-free        T^cf    = {tcf:.4} s   ({tb} symbols, any e)\n\
         \x20 power-talk channel     T^PTCh  = {t:.4} s   (of which {ti:.4} s integrity checks)\n",
        fb = l.frame_bits,
        tdt = l.t_dt,
        tc = l.t_contention,
        tcf = l.t_contention_free,
        tb = l.token_bits,
        t = l.t_ptch,
        ti = l.t_integrity,
    ))
}

/// The `--json` object: exactly these keys, durations in seconds.
pub fn to_json(d: &Ptch) -> serde_json::Value {
    json!({
        "backoff_window": d.backoff_window,
        "p_c": d.p_c,
        "t_dt": d.t_dt,
        "t_contention": d.t_contention,
        "t_contention_free": d.t_contention_free,
        "t_ptch": d.t_ptch,
    })
}

/// A readable account of the dimensioning.
pub fn describe(p: &PtchParams, d: &Ptch) -> String {
    format!(
        "Power-talk channel for U = {u} DERs and e = {e} wireless edges\n\
         \x20 frame b = {b} bits of T^pt = {tpt} s, guard τ = {tau} s, slot σ_s = {slot} s\n\
         \x20 back-off window        B       = {bw}   (p_c = {pc:.4} > p*_c = {tgt})\n\
         \x20 one transmission       T^dt    = {tdt:.4} s\n\
         \x20 contention (CSMA)      T^c     = {tc:.4} s\n\
         \x20 contention-free        T^cf    = {tcf:.4} s\n\
         \x20 power-talk channel     T^PTCh  = {t:.4} s\n",
        u = p.ders,
        e = p.edges,
        b = p.bits,
        tpt = p.symbol,
        tau = p.guard,
        slot = p.slot,
        bw = d.backoff_window,
        pc = d.p_c,
        tgt = p.target_pc,
        tdt = d.t_dt,
        tc = d.t_contention,
        tcf = d.t_contention_free,
        t = d.t_ptch,
    )
}
