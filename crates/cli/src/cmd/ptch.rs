//! `sdmg ptch`: dimensioning of the power-talk channel, for the resilient protocol
//! ([`sdmg_agent::powertalk::resilient::layout`]) and for the paper's (eqs. pc, cf).

use super::{load_scenario, print_json};
use crate::error::{CliError, Result};
use sdmg_agent::powertalk::dimensioning::{Ptch, PtchParams, dimension_layout};
use sdmg_agent::powertalk::resilient::layout::WEAKEST_MARGIN;
use sdmg_sim::ptch::{Request, dimension_request};
pub use sdmg_sim::ptch::{Resilient, TagCost, params_of};
use sdmg_sim::scenario::{Protocol, Scenario};
use std::path::PathBuf;

/// The protocol whose channel is dimensioned.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProtocolArg {
    /// Recovery rounds, announcements by interval, a threshold for any voltage-source set
    Resilient,
    /// The paper's: one contention phase and the token phase
    Paper,
}

/// Flags override the values taken from `--scenario`; without a scenario the defaults are
/// the paper's (U = 9 DERs in a full mesh, Table II) and the resilient protocol's.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The channel's protocol [default: the scenario's, else resilient]
    #[arg(long, value_enum, value_name = "PROTOCOL")]
    protocol: Option<ProtocolArg>,
    /// U, number of DERs [default: 9, or the scenario's: its online DERs for the paper
    /// protocol, all its DERs (commissioned, online or not) for the resilient one]
    #[arg(long, value_name = "U")]
    ders: Option<usize>,
    /// e, number of wireless-graph edges (paper protocol) [default: 36, a full mesh of 9, or
    /// the scenario's graph]
    #[arg(long, value_name = "E")]
    edges: Option<usize>,
    /// p*_c, target probability of a collision-free contention phase [default: 0.8]
    #[arg(long, value_name = "P")]
    target_pc: Option<f64>,
    /// σ_s, CSMA virtual slot [s] [default: 0.003]
    #[arg(long, value_name = "S")]
    slot: Option<f64>,
    /// b, bits per frame (paper protocol) [default: 8]
    #[arg(long, value_name = "B")]
    bits: Option<u32>,
    /// T^pt, symbol period [s] [default: 0.01]
    #[arg(long, value_name = "S")]
    symbol: Option<f64>,
    /// τ, guard time [s] [default: 0.0028]
    #[arg(long, value_name = "S")]
    guard: Option<f64>,
    /// R, recovery rounds after the main round (resilient protocol) [default: 3, or the
    /// scenario's]
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(0..=8))]
    recovery_rounds: Option<u32>,
    /// B_r, back-off window of each recovery round [slots] (resilient protocol) [default: 20,
    /// or the scenario's]
    #[arg(long, value_name = "B_R", value_parser = clap::value_parser!(u32).range(2..=10_000))]
    recovery_window: Option<u32>,
    /// V_max, the most voltage sources the carrier sensing is dimensioned for (resilient
    /// protocol) [default: 16, or the scenario's]
    #[arg(long, value_name = "V", value_parser = clap::value_parser!(u32).range(1..=256))]
    max_sources: Option<u32>,
    /// σ, rms noise of one bus-voltage sample [V] (resilient protocol) [default: 0.01, or the
    /// scenario's powertalk.noise]
    #[arg(long, value_name = "SIGMA")]
    noise: Option<f64>,
    /// T^pc, sampling period of the bus voltage [s] (resilient protocol) [default: 1e-4, or
    /// the scenario's control.primary_period]
    #[arg(long, value_name = "T")]
    sample_period: Option<f64>,
    /// T^tc, tertiary period, for the fit check [s] (resilient protocol) [default: 20, or the
    /// scenario's]
    #[arg(long, value_name = "T")]
    tertiary_period: Option<f64>,
    /// T^d, neighbour discovery before the channel, for the fit check [s] (resilient
    /// protocol) [default: 10, or the scenario's]
    #[arg(long, value_name = "T")]
    discovery: Option<f64>,
    /// b, symbols of an authentication tag on every claim: prints what it costs and whether
    /// the channel still fits T^tc − T^d (resilient protocol) [default: the scenario's
    /// security.frame_tag, else none]
    #[arg(long, value_name = "B", value_parser = clap::value_parser!(u32).range(1..=256))]
    tag_bits: Option<u32>,
    /// Take U and e from the scenario's DERs and wireless graph, the rest from its [powertalk]
    /// and [control]
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of the readable summary
    #[arg(long)]
    json: bool,
}

impl Args {
    fn request(&self) -> Request {
        Request {
            protocol: self.protocol.map(|p| match p {
                ProtocolArg::Resilient => Protocol::Resilient,
                ProtocolArg::Paper => Protocol::Paper,
            }),
            ders: self.ders,
            edges: self.edges,
            target_pc: self.target_pc,
            slot: self.slot,
            bits: self.bits,
            symbol: self.symbol,
            guard: self.guard,
            recovery_rounds: self.recovery_rounds,
            recovery_window: self.recovery_window,
            max_sources: self.max_sources,
            noise: self.noise,
            sample_period: self.sample_period,
            tertiary_period: self.tertiary_period,
            discovery: self.discovery,
            tag_bits: self.tag_bits,
        }
    }
}

pub fn run(args: &Args) -> Result<()> {
    let scenario = args.scenario.as_deref().map(load_scenario).transpose()?;
    let origin = args.scenario.as_ref().map(|p| p.display().to_string());
    let with_origin = scenario.as_ref().zip(origin.as_deref());
    let (p, d, out) = dimension_request(&args.request(), with_origin).map_err(CliError::input)?;
    if args.json {
        return print_json(&out);
    }
    match &out.resilient {
        Some(r) => {
            print!("{}", describe_resilient(r));
            println!("\nThe paper's dimensioning (--protocol paper), for comparison:");
            print!("{}", describe(&p, &d));
        }
        None => {
            print!("{}", describe(&p, &d));
            print!("{}", describe_layout(&p)?);
        }
    }
    Ok(())
}

/// The resilient channel a scenario's simulation runs (its `[powertalk]` and `[control]`,
/// every commissioned DER), as `sdmg ptch --scenario` prints it.
pub fn resilient_of(scenario: &Scenario) -> Result<Resilient> {
    sdmg_sim::ptch::resilient_of(scenario).map_err(CliError::run)
}

/// `w` [W] in W, kW or MW.
fn watts(w: f64) -> String {
    match w {
        w if w >= 1e6 => format!("{} MW", w / 1e6),
        w if w >= 1e3 => format!("{} kW", w / 1e3),
        w => format!("{w} W"),
    }
}

/// A readable account of the resilient channel.
pub fn describe_resilient(r: &Resilient) -> String {
    let mut s = format!(
        "Resilient power-talk channel (--protocol resilient) for U = {u} commissioned DERs\n\
         \x20 voltage sources       V_max   = {vmax}   (min(U, --max-sources))\n\
         \x20 weakest transmitter   a_min   = {amin:.4} V   (a^pt/({margin}·V_max), a^pt = {a} V)\n\
         \x20 carrier-sense level   θ       = {theta:.4} V   (a_min/2, for any set of up to V_max \
         voltage sources)\n\
         \x20 sensing window        n       = {n} samples of T^pc = {tpc} s   \
         (θ/(σ·√(2/n)) = {zn:.2} ≥ {z}, σ = {sigma} V)\n\
         \x20 slot                  σ_s'    = {slot:.4} s   (max(σ_s, τ + n·T^pc))\n\
         \x20 main round            T^cl    = {tcl:.4} s   (a slot per DER: {scb} symbols, settling \
         T^s = {ts:.4} s, τ)\n\
         \x20                       T^c     = {tc:.4} s   (U·T^cl + T^w − T^s, no contention)\n\
         \x20 quiet before sensing  T^w     = {tw:.4} s   (max(T^s, 40 ms): the primary PI's slow \
         answer decays)\n\
         \x20 one claim with its id T^dt'   = {tdt:.4} s   ({cb} symbols, T^w, τ, n·T^pc: recovery \
         rounds, repair)\n",
        vmax = r.sources,
        u = r.ders,
        amin = r.weakest,
        margin = WEAKEST_MARGIN,
        a = r.amplitude,
        theta = r.threshold,
        n = r.sense_samples,
        tpc = r.sample_period,
        zn = if r.noise > 0.0 {
            r.threshold / (r.noise * (2.0 / r.sense_samples as f64).sqrt())
        } else {
            f64::INFINITY
        },
        z = r.sense_z,
        sigma = r.noise,
        slot = r.slot,
        tdt = r.t_dt,
        cb = r.claim_symbols,
        ts = r.settle,
        tw = r.quiet,
        tcl = r.claim_slot,
        scb = r.slot_claim_symbols,
        tc = r.t_main,
    );
    if r.recovery.is_empty() {
        s += "  recovery rounds       none (R = 0): one request slot ends the rounds\n";
    }
    for k in &r.recovery {
        s += &format!(
            "  recovery round {i:<6} T^q + T^r = {tq:.4} + {tr:.4} s   (B_r = {w}, \
             K = {c} claims), ends by {end:.4} s\n",
            i = k.round,
            tq = k.t_request,
            tr = k.t_round,
            w = k.window,
            c = k.claims,
            end = k.end,
        );
    }
    for (i, a) in r.announcements.iter().enumerate() {
        let label = if i == 0 { "announcements" } else { "" };
        let why = "one slot per commissioned DER, T^s, τ; then T^w − T^s";
        s += &format!(
            "  {label:<21} {name:<7} = {t:.4} s   ({m} × {sym} symbols, {why})\n",
            name = format!("T^a({})", a.intervals),
            t = a.t_announce,
            m = a.intervals,
            sym = a.symbols,
        );
    }
    let f = &r.fit;
    let verdict = if f.fits {
        format!("fits, {:.4} s to spare", f.spare)
    } else {
        format!("does NOT fit, {:.4} s too long", -f.spare)
    };
    let hint = if f.fits {
        ""
    } else {
        "  what helps            a longer --tertiary-period, a shorter --discovery or --symbol, \
         fewer --recovery-rounds or a smaller --recovery-window, or --protocol paper\n"
    };
    s += &format!(
        "  repair                T^rep({u}) = {trep:.4} s   ({u1}·T^q + T^dt': request, one slot \
         per DER, the missed claim again)\n\
         \x20 cut-off report        T^rp({u}) = {tcut:.4} s   ({u1}·T^q: request, one slot \
         per DER, raised by a DER that hears no other on the wireless network)\n\
         \x20 channel, no loss      T^PTCh  = {tq:.4} s   (T^c + T^q + T^a({u}) + T^q + T^q)\n\
         \x20 channel, worst case   T^PTCh  = {tw:.4} s   (T^c + {rr}·(T^q + T^r) + T^a({u}) + \
         T^rep({u}) + T^rp({u}))\n\
         \x20 fit in T^tc − T^d     {need:.4} s of {budget:.4} s ({ttc} s − {td} s): {verdict}\n\
         \x20                       ({st:.4} s settling + {bl:.4} s baseline + worst case + \
         2·T^pc; {nq:.4} s without a loss)\n\
         {hint}\
         \x20 miss probability      p_f     = {pf:.3e} (a claim lost at one receiver, N = {nsym} \
         samples a symbol at a_min)\n\
         \x20                       p_main  = {pmain:.3e} (some DER misses some claim of the main \
         round: recovered or repaired)\n\
         \x20                       p_miss  = {pm:.3e} per channel (some online DER missing from \
         some roster after one repair round)\n\
         \x20                       = two claims or more missed {ptwo:.3e}\n\
         \x20                       + carrier sense {ps:.2e} ({u} DERs × {slots} slots × \
         {p1:.2e})\n\
         \x20 capacity field        {cb} bits, log scale {lo} – {hi} within ±{res:.3} % \
         (paper: {pb} bits of {step} W, ≤ {pmax} W)\n\
         \x20                       {x} more symbols per claim: U·{x}·T^pt = {tx:.4} s of the \
         main round\n",
        tq = r.t_channel_quiet,
        tw = r.t_channel,
        trep = r.t_repair,
        tcut = r.t_report,
        u = r.ders,
        u1 = r.ders + 1,
        rr = r.rounds,
        need = f.needed,
        budget = f.budget,
        ttc = f.tertiary_period,
        td = f.discovery,
        st = f.settle,
        bl = f.baseline,
        nq = f.needed_quiet,
        pm = r.p_miss,
        pf = r.p_frame,
        nsym = r.symbol_samples,
        pmain = r.p_main,
        ptwo = (r.p_miss - r.p_miss_sense).max(0.0),
        ps = r.p_miss_sense,
        slots = r.sense_slots,
        p1 = r.p_sense,
        cb = r.capacity.bits,
        lo = watts(r.capacity.min_watts),
        hi = watts(r.capacity.max_watts),
        res = 100.0 * r.capacity.resolution,
        pb = r.capacity.paper_bits,
        step = r.capacity.paper_step_watts,
        pmax = r.capacity.paper_max_watts,
        x = r.capacity.extra_symbols,
        tx = r.capacity.t_extra,
    );
    if let Some(t) = &r.tag {
        s += &describe_tag(t, r);
    }
    s
}

/// The lines of `--tag-bits`.
fn describe_tag(t: &TagCost, r: &Resilient) -> String {
    let verdict = if t.fits {
        format!("fits, {:.4} s to spare", t.spare)
    } else {
        format!(
            "does NOT fit, {:.4} s too long (it fits from T^tc = {:.4} s)",
            -t.spare, t.min_tertiary_period
        )
    };
    let TagCost {
        bits,
        t_frame,
        t_dt,
        t_main,
        t_round,
        t_repair,
        claims,
        t_channel_quiet,
        t_channel,
        t_extra,
        needed,
        ..
    } = t;
    let (u, budget) = (r.ders, r.fit.budget);
    format!(
        "  claim tag             b = {bits} symbols on every claim: +{t_frame:.4} s each (b·T^pt)\n\
         \x20                       T^dt' = {t_dt:.4} s, T^c = {t_main:.4} s, \
         T^r = {t_round:.4} s, T^rep({u}) = {t_repair:.4} s\n\
         \x20                       channel {t_channel_quiet:.4} s without a collision, \
         {t_channel:.4} s at worst (+{t_extra:.4} s: {claims} claims of the worst case)\n\
         \x20                       fit in T^tc − T^d: {needed:.4} s of {budget:.4} s: {verdict}\n"
    )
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
