//! From the raw file to a [`Scenario`]: defaults, range checks, reference resolution, grid
//! consistency and timing. The first problem found is reported, with the span of the offending
//! value (or of the table header when a required key is missing). Whether the power-talk
//! channel fits the tertiary period is a check of its own (`crate::fit`), run where a channel
//! runs; validation only records where it reports in the file ([`Site`]).

use std::collections::HashMap;
use std::ops::Range;

use toml::Spanned;

use super::raw::{
    Opt, RawControl, RawDer, RawGrid, RawLoad, RawMode, RawPolicy, RawPowerTalk, RawProtocol,
    RawScenario, RawSelection,
};
use super::{
    Bus, Control, Demand, Der, Generation, Grid, Line, Load, Mode, Policy, PowerTalk, Protocol,
    Run, Scenario, ScenarioWarning, Security, Selection, Site, Validated, Wireless,
};
use crate::keys::{ErrorKind, ScenarioError};

type Result<T> = std::result::Result<T, ScenarioError>;

/// Relative tolerance of the "whole multiple" checks of the control periods.
const MULTIPLE_TOLERANCE: f64 = 1e-9;
/// Largest accepted ratio of two control periods (keeps step counts far inside `u64`).
const MAX_PERIOD_RATIO: f64 = 1e12;
/// Name of the implicit bus of a grid without `[[grid.bus]]`.
const IMPLICIT_BUS: &str = "bus";

/// A range rule for a number, with the message it produces.
#[derive(Clone, Copy)]
pub(super) enum Rule {
    /// any finite number
    Finite,
    /// > 0
    Positive,
    /// >= 0
    NonNegative,
    /// in (0, 1)
    OpenUnit,
    /// in [0, 1)
    HalfOpenUnit,
}

impl Rule {
    fn holds(self, x: f64) -> bool {
        match self {
            Rule::Finite => true,
            Rule::Positive => x > 0.0,
            Rule::NonNegative => x >= 0.0,
            Rule::OpenUnit => x > 0.0 && x < 1.0,
            Rule::HalfOpenUnit => (0.0..1.0).contains(&x),
        }
    }

    fn describe(self, unit: &str) -> String {
        let u = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        match self {
            Rule::Finite => "must be a finite number".to_owned(),
            Rule::Positive => format!("must be > 0{u}"),
            Rule::NonNegative => format!("must be >= 0{u}"),
            Rule::OpenUnit => "must be in (0, 1), exclusive".to_owned(),
            Rule::HalfOpenUnit => "must be in [0, 1)".to_owned(),
        }
    }
}

/// The text being validated, for positions and quotes of the source.
pub(super) struct Cx<'a> {
    pub(super) text: &'a str,
    pub(super) origin: &'a str,
    /// Byte offset of the start of every line after the first: the line of an offset is a
    /// binary search, not a count of the newlines before it (which made validating a file of
    /// many entries quadratic in its length).
    line_starts: Vec<usize>,
}

impl Cx<'_> {
    pub(super) fn err(&self, span: &Range<usize>, key: &str, message: String) -> ScenarioError {
        ScenarioError::at(
            self.origin,
            self.text,
            ErrorKind::Invalid,
            span.start,
            Some(key.to_owned()),
            message,
        )
    }

    pub(super) fn err_at<T>(&self, v: &Spanned<T>, key: &str, message: String) -> ScenarioError {
        self.err(&v.span(), key, message)
    }

    fn line<T>(&self, v: &Spanned<T>) -> usize {
        self.line_at(v.span().start)
    }

    /// The 1-based line of byte offset `at`.
    pub(super) fn line_at(&self, at: usize) -> usize {
        self.line_starts.partition_point(|&start| start <= at) + 1
    }

    /// The value as written in the file (`-5`, `1e-3`, `inf`), falling back to `fallback`.
    fn src(&self, span: Range<usize>, fallback: impl FnOnce() -> String) -> String {
        match self.text.get(span) {
            Some(s) if !s.trim().is_empty() => s.trim().to_owned(),
            _ => fallback(),
        }
    }

    pub(super) fn quote_num(&self, v: &Spanned<f64>) -> String {
        self.src(v.span(), || v.get_ref().to_string())
    }

    /// Checks an optional number against `rule`, else `default`.
    fn num(&self, v: &Opt<f64>, key: &str, unit: &str, rule: Rule, default: f64) -> Result<f64> {
        match v {
            None => Ok(default),
            Some(v) => self.checked(v, key, unit, rule),
        }
    }

    /// Checks an optional integer in `0..=max` (`why` follows the range in the message), else
    /// `default`.
    fn count(
        &self,
        v: &Opt<i64>,
        key: &str,
        max: usize,
        why: &str,
        default: usize,
    ) -> Result<usize> {
        let Some(v) = v else {
            return Ok(default);
        };
        match usize::try_from(*v.get_ref()) {
            Ok(n) if n <= max => Ok(n),
            _ => Err(self.err_at(
                v,
                key,
                format!("must be an integer in 0..={max}{why}, got {}", v.get_ref()),
            )),
        }
    }

    /// Checks a required number against `rule`; `missing` explains what to write.
    fn req_num(
        &self,
        v: &Opt<f64>,
        key: &str,
        unit: &str,
        rule: Rule,
        table: &Range<usize>,
        missing: &str,
    ) -> Result<f64> {
        match v {
            None => Err(self.err(table, key, format!("missing; {missing}"))),
            Some(v) => self.checked(v, key, unit, rule),
        }
    }

    pub(super) fn checked(
        &self,
        v: &Spanned<f64>,
        key: &str,
        unit: &str,
        rule: Rule,
    ) -> Result<f64> {
        let x = *v.get_ref();
        if !x.is_finite() {
            return Err(self.err_at(
                v,
                key,
                format!("must be a finite number, got {}", self.quote_num(v)),
            ));
        }
        if !rule.holds(x) {
            return Err(self.err_at(
                v,
                key,
                format!("{}, got {}", rule.describe(unit), self.quote_num(v)),
            ));
        }
        Ok(x)
    }

    /// A position `[x, y]` of finite numbers [m].
    pub(super) fn point(&self, v: &Spanned<Vec<f64>>, key: &str) -> Result<[f64; 2]> {
        match v.get_ref().as_slice() {
            &[x, y] if x.is_finite() && y.is_finite() => Ok([x, y]),
            &[_, _] => Err(self.err_at(
                v,
                key,
                format!(
                    "coordinates must be finite numbers, got {}",
                    self.src(v.span(), || format!("{:?}", v.get_ref()))
                ),
            )),
            other => Err(self.err_at(
                v,
                key,
                format!(
                    "must be a point [x, y] in m (2 numbers), got {} number{}",
                    other.len(),
                    if other.len() == 1 { "" } else { "s" }
                ),
            )),
        }
    }

    /// A non-empty string id that can stand in a CSV header or cell as it is (the time
    /// series names its columns `v_<bus>`): no comma, quote or line break.
    fn id_string(&self, v: &Spanned<String>, key: &str) -> Result<String> {
        let s = v.get_ref();
        if s.trim().is_empty() {
            return Err(self.err_at(v, key, "must not be empty".to_owned()));
        }
        if let Some(c) = s.chars().find(|c| matches!(c, ',' | '"' | '\n' | '\r')) {
            return Err(self.err_at(
                v,
                key,
                format!(
                    "{s:?} contains {c:?}: ids name CSV columns, so no comma, quote or line break"
                ),
            ));
        }
        Ok(s.clone())
    }

    /// A DER id as written (an integer in 1..=u32::MAX).
    pub(super) fn der_id(&self, v: &Spanned<i64>, key: &str) -> Result<u32> {
        match u32::try_from(*v.get_ref()) {
            Ok(id) if id >= 1 => Ok(id),
            _ => Err(self.err_at(
                v,
                key,
                format!(
                    "a DER id must be a positive integer (1 ..= {}), got {}",
                    u32::MAX,
                    v.get_ref()
                ),
            )),
        }
    }
}

/// Bus ids in the text of a message: `"a", "b", "c"` (at most 8, then `…`).
pub(super) fn list_ids<'a>(ids: impl Iterator<Item = &'a str>) -> String {
    let ids: Vec<String> = ids.map(|s| format!("\"{s}\"")).collect();
    if ids.len() > 8 {
        format!("{}, …", ids[..8].join(", "))
    } else {
        ids.join(", ")
    }
}

fn list_nums(ids: impl Iterator<Item = u32>) -> String {
    let ids: Vec<String> = ids.map(|s| s.to_string()).collect();
    if ids.len() > 12 {
        format!("{}, …", ids[..12].join(", "))
    } else {
        ids.join(", ")
    }
}

/// The line at which each id of a list of tables was first given, to refuse one given twice.
struct FirstLines<K>(HashMap<K, usize>);

impl<K> Default for FirstLines<K> {
    fn default() -> Self {
        FirstLines(HashMap::new())
    }
}

impl<K: Eq + std::hash::Hash> FirstLines<K> {
    /// Records `id`, written at `span`; refuses it if given before, as "`named` appears twice
    /// (first at line …)`note`".
    fn record(
        &mut self,
        cx: &Cx<'_>,
        span: &Range<usize>,
        key: &str,
        id: K,
        named: &str,
        note: &str,
    ) -> Result<()> {
        if let Some(first) = self.0.get(&id) {
            return Err(cx.err(
                span,
                key,
                format!("{named} appears twice (first at line {first}){note}"),
            ));
        }
        self.0.insert(id, cx.line_at(span.start));
        Ok(())
    }
}

/// A section's values: its defaults when the scenario has no table `raw`, else what `read`
/// makes of the table and the defaults.
fn section<R, T: Default>(raw: &Opt<R>, read: impl FnOnce(&R, T) -> Result<T>) -> Result<T> {
    match raw {
        None => Ok(T::default()),
        Some(t) => read(t.get_ref(), T::default()),
    }
}

pub(crate) fn validate(raw: RawScenario, text: &str, origin: &str) -> Result<Validated> {
    let cx = Cx {
        text,
        origin,
        line_starts: text.match_indices('\n').map(|(i, _)| i + 1).collect(),
    };

    let name = raw
        .name
        .as_ref()
        .map_or_else(|| "unnamed".to_owned(), |n| n.get_ref().clone());
    let seed = match &raw.seed {
        None => 0,
        Some(s) => u64::try_from(*s.get_ref()).map_err(|_| {
            cx.err_at(
                s,
                "seed",
                format!(
                    "must be >= 0 (an integer up to 2^63 - 1), got {}",
                    s.get_ref()
                ),
            )
        })?,
    };

    der_count(&cx, &raw)?;
    let (grid, bus_listed) = grid(&cx, raw.grid.as_ref())?;
    let control = control(&cx, raw.control.as_ref())?;
    let generation = match &raw.generation {
        None => None,
        Some(t) => {
            let g = Generation::default();
            let t = t.get_ref();
            let min = cx.num(&t.min, "generation.min", "W", Rule::NonNegative, g.min)?;
            let max = cx.num(&t.max, "generation.max", "W", Rule::NonNegative, g.max)?;
            if max < min {
                let at = t.max.as_ref().or(t.min.as_ref()).map(|v| v.span());
                return Err(cx.err(
                    &at.unwrap_or(0..0),
                    if t.max.is_some() {
                        "generation.max"
                    } else {
                        "generation.min"
                    },
                    format!(
                        "generation.max = {max} W must be >= generation.min = {min} W \
                         (capacities are drawn uniformly in [min, max])"
                    ),
                ));
            }
            Some(Generation { min, max })
        }
    };

    let (ders, der_lines) = ders(
        &cx,
        raw.der.as_deref(),
        &grid,
        bus_listed,
        &control,
        generation.as_ref(),
    )?;
    let loads = loads(&cx, raw.load.as_deref(), &grid, bus_listed)?;
    check_connected(&cx, raw.grid.as_ref(), &grid, &ders)?;

    let demand = section(&raw.demand, |t, d: Demand| {
        Ok(Demand {
            mean: cx.num(&t.mean, "demand.mean", "W", Rule::NonNegative, d.mean)?,
            std: cx.num(&t.std, "demand.std", "W", Rule::Positive, d.std)?,
        })
    })?;

    let selection = selection(&cx, raw.selection.as_ref(), &ders, &der_lines)?;

    let wireless = section(&raw.wireless, |t, w: Wireless| {
        Ok(Wireless {
            range: cx.num(&t.range, "wireless.range", "m", Rule::Positive, w.range)?,
            loss: cx.num(&t.loss, "wireless.loss", "", Rule::HalfOpenUnit, w.loss)?,
        })
    })?;

    let security = section(&raw.security, |t, s: Security| {
        let secret = match &t.secret {
            None => s.secret,
            Some(v) if v.get_ref().is_empty() => {
                return Err(cx.err_at(v, "security.secret", "must not be empty".to_owned()));
            }
            Some(v) => v.get_ref().clone(),
        };
        let trim = cx.count(&t.trim, "security.trim", 8, "", s.trim)?;
        let plausibility = cx.num(
            &t.plausibility,
            "security.plausibility",
            "",
            Rule::HalfOpenUnit,
            s.plausibility,
        )?;
        let frame_tag = cx.count(
            &t.frame_tag,
            "security.frame_tag",
            sdmg_agent::powertalk::resilient::frames::MAX_TAG_BITS,
            " (symbols of the tag on every power-talk claim)",
            s.frame_tag,
        )?;
        let flag =
            |v: &Option<Spanned<bool>>, default: bool| v.as_ref().map_or(default, |v| *v.get_ref());
        Ok(Security {
            authentication: flag(&t.authentication, s.authentication),
            secret,
            trim,
            plausibility,
            frame_tag,
            claims: flag(&t.claims, s.claims),
            exclude_flagged: flag(&t.exclude_flagged, s.exclude_flagged),
        })
    })?;

    let tertiary_span = raw
        .control
        .as_ref()
        .and_then(|c| c.get_ref().tertiary_period.as_ref())
        .map(|v| v.span());
    // Discovery and the power-talk channel run each tertiary period only under DVSSS.
    let dynamic = selection.policy == Policy::Dynamic;
    let powertalk = powertalk(
        &cx,
        raw.powertalk.as_ref(),
        &control,
        tertiary_span.clone(),
        dynamic,
    )?;
    if dynamic {
        let v_ref_span = raw
            .grid
            .as_ref()
            .and_then(|g| g.get_ref().v_ref.as_ref())
            .map(|v| v.span());
        let primary_span = raw
            .control
            .as_ref()
            .and_then(|c| c.get_ref().primary_period.as_ref())
            .map(|v| v.span());
        symbol_physics(
            &cx,
            raw.powertalk.as_ref(),
            &powertalk,
            (grid.v_ref, v_ref_span),
            (control.primary_period, primary_span),
        )?;
    }
    let selection = Selection {
        robust: raw
            .selection
            .as_ref()
            .and_then(|s| s.get_ref().robust.as_ref())
            .map_or(powertalk.protocol == Protocol::Resilient, |v| *v.get_ref()),
        ..selection
    };
    // Where the channel's fit (a check of its own, `crate::fit`) reports a misfit: the
    // tertiary period, the discovery, else the [control] table (where to set the tertiary
    // period), else [powertalk], else the last [[der]] (the DERs make the length).
    let site = Site {
        origin: origin.to_owned(),
        text: text.to_owned(),
        tertiary: tertiary_span.map(|s| s.start),
        discovery: raw
            .powertalk
            .as_ref()
            .and_then(|t| t.get_ref().discovery.as_ref())
            .map(|v| v.span().start),
        powertalk: raw.powertalk.as_ref().map(|t| t.span().start),
        fallback: raw
            .control
            .as_ref()
            .map(|c| c.span().start)
            .or(raw.powertalk.as_ref().map(|t| t.span().start))
            .or(raw
                .der
                .as_deref()
                .and_then(|d| d.last())
                .map(|d| d.span().start)),
    };

    let run = Run {
        duration: match raw.run.as_ref().map(|r| &r.get_ref().duration) {
            Some(v) => cx.num(
                v,
                "run.duration",
                "s",
                Rule::Positive,
                3.0 * control.tertiary_period,
            )?,
            None => 3.0 * control.tertiary_period,
        },
    };

    let events = super::events::events(
        &cx,
        raw.event.as_deref(),
        (&grid.buses, bus_listed),
        &ders,
        &der_lines,
        &loads,
    )?;

    let warnings = drawn_capacities(&cx, raw.der.as_deref(), generation.as_ref());
    let scenario = Scenario {
        name,
        seed,
        grid,
        ders,
        loads,
        demand,
        generation,
        selection,
        wireless,
        security,
        control,
        powertalk,
        run,
        events,
    };
    Ok(Validated {
        scenario,
        warnings,
        site,
    })
}

/// The grid, and whether buses were listed explicitly.
fn grid(cx: &Cx<'_>, raw: Option<&Spanned<RawGrid>>) -> Result<(Grid, bool)> {
    let empty = RawGrid {
        v_ref: None,
        capacitance: None,
        bus: None,
        line: None,
    };
    let g = raw.map_or(&empty, |g| g.get_ref());
    let v_ref = cx.num(&g.v_ref, "grid.v_ref", "V", Rule::Positive, 380.0)?;
    let capacitance = cx.num(
        &g.capacitance,
        "grid.capacitance",
        "F",
        Rule::Positive,
        2.2e-3,
    )?;

    let listed = g.bus.as_deref().unwrap_or_default();
    let mut buses = Vec::with_capacity(listed.len().max(1));
    let mut first_line = FirstLines::default();
    for b in listed {
        let t = b.get_ref();
        let v = t.id.as_ref().ok_or_else(|| {
            cx.err_at(
                b,
                "grid.bus.id",
                "missing; every [[grid.bus]] needs an id (a name such as \"b1\")".to_owned(),
            )
        })?;
        let id = cx.id_string(v, "grid.bus.id")?;
        let named = format!("bus id \"{id}\"");
        first_line.record(cx, &v.span(), "grid.bus.id", id.clone(), &named, "")?;
        let c = cx.num(
            &t.capacitance,
            "grid.bus.capacitance",
            "F",
            Rule::Positive,
            capacitance,
        )?;
        buses.push(Bus { id, capacitance: c });
    }
    let bus_listed = !buses.is_empty();
    if !bus_listed {
        buses.push(Bus {
            id: IMPLICIT_BUS.to_owned(),
            capacitance,
        });
    }

    let mut lines = Vec::new();
    for l in g.line.as_deref().unwrap_or_default() {
        let t = l.get_ref();
        let end = |v: &Opt<String>, key: &str| -> Result<(usize, Range<usize>)> {
            let Some(v) = v else {
                return Err(cx.err_at(
                    l,
                    key,
                    "missing; every [[grid.line]] needs `from` and `to` bus ids".to_owned(),
                ));
            };
            let id = v.get_ref();
            match buses.iter().position(|b| &b.id == id) {
                Some(i) => Ok((i, v.span())),
                None => Err(cx.err_at(v, key, unknown_bus(id, &buses, bus_listed))),
            }
        };
        let (from, _) = end(&t.from, "grid.line.from")?;
        let (to, to_span) = end(&t.to, "grid.line.to")?;
        if from == to {
            return Err(cx.err(
                &to_span,
                "grid.line.to",
                format!(
                    "a line must join two different buses, but from and to are both \"{}\"",
                    buses[from].id
                ),
            ));
        }
        let resistance = cx.req_num(
            &t.resistance,
            "grid.line.resistance",
            "Ω",
            Rule::Positive,
            &l.span(),
            "every [[grid.line]] needs a resistance in Ω (> 0)",
        )?;
        let inductance = cx.num(
            &t.inductance,
            "grid.line.inductance",
            "H",
            Rule::NonNegative,
            0.0,
        )?;
        lines.push(Line {
            from,
            to,
            resistance,
            inductance,
        });
    }

    Ok((
        Grid {
            v_ref,
            buses,
            lines,
        },
        bus_listed,
    ))
}

pub(super) fn unknown_bus(id: &str, buses: &[Bus], listed: bool) -> String {
    if listed {
        format!(
            "unknown bus \"{id}\" (buses: {})",
            list_ids(buses.iter().map(|b| b.id.as_str()))
        )
    } else {
        format!(
            "unknown bus \"{id}\" (without [[grid.bus]] entries the grid is the single bus \
             \"{IMPLICIT_BUS}\")"
        )
    }
}

/// Resolves the `bus` key of a DER or load.
fn bus_ref(
    cx: &Cx<'_>,
    v: &Opt<String>,
    key: &str,
    table: &Range<usize>,
    grid: &Grid,
    listed: bool,
    what: &str,
) -> Result<usize> {
    match v {
        None if grid.buses.len() == 1 => Ok(0),
        None => Err(cx.err(
            table,
            key,
            format!(
                "missing; the grid has {} buses, so every {what} must name its bus ({})",
                grid.buses.len(),
                list_ids(grid.buses.iter().map(|b| b.id.as_str()))
            ),
        )),
        Some(v) => grid
            .buses
            .iter()
            .position(|b| &b.id == v.get_ref())
            .ok_or_else(|| cx.err_at(v, key, unknown_bus(v.get_ref(), &grid.buses, listed))),
    }
}

fn control(cx: &Cx<'_>, raw: Option<&Spanned<RawControl>>) -> Result<Control> {
    let d = Control::default();
    let Some(t) = raw.map(|t| t.get_ref()) else {
        return Ok(d);
    };
    let period =
        |v: &Opt<f64>, key: &str, default: f64| cx.num(v, key, "s", Rule::Positive, default);
    let gain =
        |v: &Opt<f64>, key: &str, default: f64| cx.num(v, key, "", Rule::NonNegative, default);
    let c = Control {
        secondary: t.secondary.as_ref().map_or(d.secondary, |v| *v.get_ref()),
        droop: cx.num(&t.droop, "control.droop", "Ω", Rule::Positive, d.droop)?,
        primary_period: period(
            &t.primary_period,
            "control.primary_period",
            d.primary_period,
        )?,
        secondary_period: period(
            &t.secondary_period,
            "control.secondary_period",
            d.secondary_period,
        )?,
        tertiary_period: period(
            &t.tertiary_period,
            "control.tertiary_period",
            d.tertiary_period,
        )?,
        kp_primary: gain(&t.kp_primary, "control.kp_primary", d.kp_primary)?,
        ki_primary: gain(&t.ki_primary, "control.ki_primary", d.ki_primary)?,
        kp_v: gain(&t.kp_v, "control.kp_v", d.kp_v)?,
        ki_v: gain(&t.ki_v, "control.ki_v", d.ki_v)?,
        kp_i: gain(&t.kp_i, "control.kp_i", d.kp_i)?,
        ki_i: gain(&t.ki_i, "control.ki_i", d.ki_i)?,
        current_filter: cx.num(
            &t.current_filter,
            "control.current_filter",
            "s",
            Rule::NonNegative,
            d.current_filter,
        )?,
        secondary_form: match t.secondary_form.as_ref().map(|f| *f.get_ref()) {
            None => d.secondary_form,
            Some(super::raw::RawSecondaryForm::Consistent) => super::SecondaryForm::Consistent,
            Some(super::raw::RawSecondaryForm::Paper) => super::SecondaryForm::Paper,
        },
    };
    whole_multiple(
        cx,
        (
            "secondary_period",
            "T^sc",
            c.secondary_period,
            &t.secondary_period,
        ),
        (
            "primary_period",
            "T^pc",
            c.primary_period,
            &t.primary_period,
        ),
    )?;
    whole_multiple(
        cx,
        (
            "tertiary_period",
            "T^tc",
            c.tertiary_period,
            &t.tertiary_period,
        ),
        (
            "secondary_period",
            "T^sc",
            c.secondary_period,
            &t.secondary_period,
        ),
    )?;
    Ok(c)
}

/// Checks that period `long` is a whole multiple (>= 1) of period `short`; the error points at
/// whichever of the two the file sets (the longer one if both).
fn whole_multiple(
    cx: &Cx<'_>,
    long: (&str, &str, f64, &Opt<f64>),
    short: (&str, &str, f64, &Opt<f64>),
) -> Result<()> {
    let (lname, lsym, l, lraw) = long;
    let (sname, ssym, s, sraw) = short;
    let ratio = l / s;
    let n = ratio.round();
    if n >= 1.0 && ratio <= MAX_PERIOD_RATIO && (ratio - n).abs() <= MULTIPLE_TOLERANCE * n {
        return Ok(());
    }
    let shown = (ratio * 1e6).round() / 1e6;
    let limit = if ratio > MAX_PERIOD_RATIO {
        format!(" (at most n = {MAX_PERIOD_RATIO:e} is supported)")
    } else {
        String::new()
    };
    let (span, key, message) = match (lraw, sraw) {
        (Some(v), _) => (
            v.span(),
            lname,
            format!(
                "must be a whole multiple of control.{sname} = {s} s ({lsym} = n·{ssym}, n >= 1), \
                 got {l} s = {shown} × {ssym}{limit}"
            ),
        ),
        (None, Some(v)) => (
            v.span(),
            sname,
            format!(
                "control.{lname} = {l} s must be a whole multiple of this period \
                 ({lsym} = n·{ssym}, n >= 1), got {s} s, so {lsym} = {shown} × {ssym}{limit}"
            ),
        ),
        (None, None) => (
            0..0,
            lname,
            format!("must be a whole multiple of control.{sname} = {s} s"),
        ),
    };
    Err(cx.err(&span, &format!("control.{key}"), message))
}

/// Under the dynamic policy power talk names every DER by an 8-bit id (1 ..= 255), so a file
/// of more `[[der]]` entries is refused before any of them is read, not after seconds of
/// validating them until the power-talk channel's length refuses the file.
fn der_count(cx: &Cx<'_>, raw: &RawScenario) -> Result<()> {
    let limit = super::powertalk::MAX_ID as usize;
    let ders = raw.der.as_deref().unwrap_or_default();
    let policy = raw
        .selection
        .as_ref()
        .and_then(|s| s.get_ref().policy.as_ref());
    if ders.len() <= limit || policy.is_some_and(|p| *p.get_ref() == RawPolicy::Static) {
        return Ok(());
    }
    Err(cx.err(
        &ders[limit].span(),
        "der",
        format!(
            "{} [[der]] entries, more than the limit of {limit} DERs under policy = \"dynamic\": \
             power talk carries 8-bit DER ids (1 ..= {limit})",
            ders.len()
        ),
    ))
}

/// The DERs sorted by id, and the line of each one's `[[der]]` (same order).
fn ders(
    cx: &Cx<'_>,
    raw: Option<&[Spanned<RawDer>]>,
    grid: &Grid,
    listed: bool,
    control: &Control,
    generation: Option<&Generation>,
) -> Result<(Vec<Der>, Vec<usize>)> {
    let raw = raw.unwrap_or_default();
    if raw.is_empty() {
        return Err(ScenarioError::keyed(
            cx.origin,
            "der",
            "no [[der]] entry; a scenario needs at least one DER \
             (id, position and capacity)"
                .to_owned(),
        ));
    }
    let mut out: Vec<(Der, usize)> = Vec::with_capacity(raw.len());
    let mut first_line = FirstLines::default();
    for d in raw {
        let t: &RawDer = d.get_ref();
        let span = d.span();
        let v = t.id.as_ref().ok_or_else(|| {
            cx.err(
                &span,
                "der.id",
                "missing; every [[der]] needs an id (a positive integer)".to_owned(),
            )
        })?;
        let id = cx.der_id(v, "der.id")?;
        first_line.record(cx, &v.span(), "der.id", id, &format!("der id {id}"), "")?;
        let position = match &t.position {
            None => {
                return Err(cx.err(
                    &span,
                    "der.position",
                    format!("missing for der {id}; every [[der]] needs a position [x, y] in m"),
                ));
            }
            Some(p) => cx.point(p, "der.position")?,
        };
        let capacity = cx.req_num(
            &t.capacity,
            "der.capacity",
            "W",
            Rule::NonNegative,
            &span,
            &format!(
                "der {id} needs its capacity P_u,M in W (with [generation] only \
                 `sdmg select` uses it: a run draws every period's)"
            ),
        )?;
        let rating = der_rating(cx, t, id, capacity, generation)?;
        let bus = bus_ref(cx, &t.bus, "der.bus", &span, grid, listed, "[[der]]")?;
        let droop = cx.num(&t.droop, "der.droop", "Ω", Rule::Positive, control.droop)?;
        let mode = match t.mode.as_ref().map(|m| *m.get_ref()) {
            None | Some(RawMode::Auto) => Mode::Auto,
            Some(RawMode::Vsc) => Mode::Vsc,
            Some(RawMode::Csc) => Mode::Csc,
        };
        let online = t.online.as_ref().is_none_or(|o| *o.get_ref());
        out.push((
            Der {
                id,
                position,
                capacity,
                rating,
                bus,
                droop,
                mode,
                online,
            },
            cx.line_at(span.start),
        ));
    }
    if !out.iter().any(|(d, _)| d.online && d.mode != Mode::Csc) {
        return Err(cx.err(
            &raw[0].span(),
            "der",
            "no DER can hold the bus voltage at t = 0: at least one [[der]] must be online \
             with mode \"auto\" or \"vsc\" (an islanded grid needs a voltage source)"
                .to_owned(),
        ));
    }
    out.sort_by_key(|(d, _)| d.id);
    Ok(out.into_iter().unzip())
}

/// A warning for each listed capacity that no draw of `[generation]` can give: every period's
/// capacity is drawn, the first one's at t = 0 too, so a run never uses it, and an edit of it
/// would otherwise change `sdmg select` alone, silently.
fn drawn_capacities(
    cx: &Cx<'_>,
    raw: Option<&[Spanned<RawDer>]>,
    generation: Option<&Generation>,
) -> Vec<ScenarioWarning> {
    let Some(g) = generation else {
        return Vec::new();
    };
    let listed = raw.unwrap_or_default().iter().filter_map(|d| {
        let t = d.get_ref();
        Some((t.id.as_ref()?.get_ref(), t.capacity.as_ref()?))
    });
    listed
        .filter(|(_, p)| !(g.min..=g.max).contains(p.get_ref()))
        .map(|(id, p)| ScenarioWarning {
            origin: cx.origin.to_owned(),
            line: cx.line(p),
            key: "der.capacity".to_owned(),
            message: format!(
                "DER {id}: capacity = {} W lies outside [generation]'s [{}, {}] W; every \
                 period's capacity is drawn (the first at t = 0), so a run never uses it: it \
                 sets only `sdmg select`'s capacities",
                cx.quote_num(p),
                g.min,
                g.max
            ),
        })
        .collect()
}

/// `[[der]] rating` [W]: by default the capacity, or `[generation] max` when capacities are
/// drawn; never below either (an honest claim never exceeds the rating).
fn der_rating(
    cx: &Cx<'_>,
    t: &RawDer,
    id: u32,
    capacity: f64,
    generation: Option<&Generation>,
) -> Result<f64> {
    let (floor, what) = match generation {
        Some(g) => (g.max, format!("generation.max = {} W", g.max)),
        None => (capacity, format!("its capacity = {capacity} W")),
    };
    let Some(v) = &t.rating else {
        return Ok(floor);
    };
    let rating = cx.checked(v, "der.rating", "W", Rule::Positive)?;
    if rating < floor {
        return Err(cx.err_at(
            v,
            "der.rating",
            format!(
                "der {id} has rating {} W below {what}: the rating is the most it can ever                  claim on power talk",
                cx.quote_num(v)
            ),
        ));
    }
    Ok(rating)
}

fn loads(
    cx: &Cx<'_>,
    raw: Option<&[Spanned<RawLoad>]>,
    grid: &Grid,
    listed: bool,
) -> Result<Vec<Load>> {
    let mut out = Vec::new();
    let mut first_line = FirstLines::default();
    for (n, l) in raw.unwrap_or_default().iter().enumerate() {
        let t: &RawLoad = l.get_ref();
        let (id, id_span, defaulted) = match &t.id {
            Some(v) => (cx.id_string(v, "load.id")?, v.span(), false),
            None => (format!("load{}", n + 1), l.span(), true),
        };
        let note = if defaulted {
            format!(" (\"{id}\" is the default id of [[load]] number {})", n + 1)
        } else {
            String::new()
        };
        let named = format!("load id \"{id}\"");
        first_line.record(cx, &id_span, "load.id", id.clone(), &named, &note)?;
        let bus = bus_ref(cx, &t.bus, "load.bus", &l.span(), grid, listed, "[[load]]")?;
        let power = cx.req_num(
            &t.power,
            "load.power",
            "W",
            Rule::Positive,
            &l.span(),
            &format!("load \"{id}\" needs the power in W it draws at v_ref"),
        )?;
        out.push(Load { id, bus, power });
    }
    Ok(out)
}

/// Every bus must reach a bus with a DER through the lines (a floating bus has no voltage).
fn check_connected(
    cx: &Cx<'_>,
    raw: Option<&Spanned<RawGrid>>,
    grid: &Grid,
    ders: &[Der],
) -> Result<()> {
    let n = grid.buses.len();
    if n <= 1 {
        return Ok(());
    }
    let mut adjacent = vec![Vec::new(); n];
    for l in &grid.lines {
        adjacent[l.from].push(l.to);
        adjacent[l.to].push(l.from);
    }
    let mut reached = vec![false; n];
    let mut stack: Vec<usize> = ders.iter().map(|d| d.bus).collect();
    for &b in &stack {
        reached[b] = true;
    }
    while let Some(b) = stack.pop() {
        for &c in &adjacent[b] {
            if !reached[c] {
                reached[c] = true;
                stack.push(c);
            }
        }
    }
    let Some(floating) = reached.iter().position(|r| !r) else {
        return Ok(());
    };
    let raw_bus = raw
        .and_then(|g| g.get_ref().bus.as_ref())
        .and_then(|b| b.get(floating));
    let span = raw_bus
        .map(|b| b.get_ref().id.as_ref().map_or(b.span(), |id| id.span()))
        .unwrap_or(0..0);
    Err(cx.err(
        &span,
        "grid.bus",
        format!(
            "bus \"{}\" has no path to any source: no [[grid.line]] chain connects it to a bus \
             with a [[der]]",
            grid.buses[floating].id
        ),
    ))
}

fn selection(
    cx: &Cx<'_>,
    raw: Option<&Spanned<RawSelection>>,
    ders: &[Der],
    der_lines: &[usize],
) -> Result<Selection> {
    let d = Selection::default();
    let Some(section) = raw else {
        return Ok(d);
    };
    let t = section.get_ref();
    let p_abs = cx.num(&t.p_abs, "selection.p_abs", "", Rule::OpenUnit, d.p_abs)?;
    let policy = match t.policy.as_ref().map(|p| *p.get_ref()) {
        None | Some(RawPolicy::Dynamic) => Policy::Dynamic,
        Some(RawPolicy::Static) => Policy::Static,
    };
    let static_set = match &t.static_set {
        None if policy == Policy::Static => {
            let span = t.policy.as_ref().map_or(section.span(), |p| p.span());
            return Err(cx.err(
                &span,
                "selection.static",
                "missing; policy = \"static\" needs the list of DER ids that act as voltage \
                 sources, e.g. static = [1, 2, 4, 5]"
                    .to_owned(),
            ));
        }
        None => None,
        Some(list) => {
            if list.get_ref().is_empty() {
                return Err(cx.err_at(
                    list,
                    "selection.static",
                    "must list at least one DER id".to_owned(),
                ));
            }
            let mut ids: Vec<u32> = Vec::with_capacity(list.get_ref().len());
            for v in list.get_ref() {
                let id = cx.der_id(v, "selection.static")?;
                let Ok(index) = ders.binary_search_by_key(&id, |d| d.id) else {
                    return Err(cx.err_at(v, "selection.static", unknown_der(id, ders)));
                };
                if ids.contains(&id) {
                    return Err(cx.err_at(
                        v,
                        "selection.static",
                        format!("der id {id} is listed twice"),
                    ));
                }
                // A fixed mode binds under every policy: with "dynamic" this is the
                // commissioning set, and the run must not start against the DER's mode.
                if ders[index].mode == Mode::Csc {
                    return Err(cx.err_at(
                        v,
                        "selection.static",
                        format!(
                            "der {id} has mode = \"csc\" (line {}) and cannot be in the static \
                             voltage source set",
                            der_lines[index]
                        ),
                    ));
                }
                ids.push(id);
            }
            if let Some(i) = ders
                .iter()
                .position(|d| d.mode == Mode::Vsc && !ids.contains(&d.id))
            {
                return Err(cx.err_at(
                    list,
                    "selection.static",
                    format!(
                        "der {} has mode = \"vsc\" (line {}) but is not in the static \
                         voltage source set",
                        ders[i].id, der_lines[i]
                    ),
                ));
            }
            if policy == Policy::Static
                && !ids.iter().any(|id| {
                    ders.binary_search_by_key(id, |d| d.id)
                        .is_ok_and(|i| ders[i].online)
                })
            {
                return Err(cx.err_at(
                    list,
                    "selection.static",
                    "no DER of the static set is online at t = 0, so nothing holds the bus \
                     voltage"
                        .to_owned(),
                ));
            }
            ids.sort_unstable();
            Some(ids)
        }
    };
    Ok(Selection {
        p_abs,
        policy,
        static_set,
        // Resolved once the protocol is known (its default follows it).
        robust: d.robust,
    })
}

pub(super) fn unknown_der(id: u32, ders: &[Der]) -> String {
    format!(
        "unknown der id {id} (ders: {})",
        list_nums(ders.iter().map(|d| d.id))
    )
}

fn powertalk(
    cx: &Cx<'_>,
    raw: Option<&Spanned<RawPowerTalk>>,
    control: &Control,
    tertiary_span: Option<Range<usize>>,
    dynamic: bool,
) -> Result<PowerTalk> {
    let d = PowerTalk::default();
    let Some(t) = raw.map(|t| t.get_ref()) else {
        if dynamic && d.discovery >= control.tertiary_period {
            return Err(discovery_too_long(
                cx,
                None,
                tertiary_span,
                d.discovery,
                control,
            ));
        }
        return Ok(d);
    };
    let bits = match &t.bits {
        None => d.bits,
        Some(v) => match u32::try_from(*v.get_ref()) {
            Ok(b) if (1..=64).contains(&b) => b,
            _ => {
                return Err(cx.err_at(
                    v,
                    "powertalk.bits",
                    format!(
                        "must be an integer in 1 ..= 64 (bits of a power-talk packet), got {}",
                        v.get_ref()
                    ),
                ));
            }
        },
    };
    let p = PowerTalk {
        slot: cx.num(&t.slot, "powertalk.slot", "s", Rule::Positive, d.slot)?,
        bits,
        symbol: cx.num(&t.symbol, "powertalk.symbol", "s", Rule::Positive, d.symbol)?,
        amplitude: cx.num(
            &t.amplitude,
            "powertalk.amplitude",
            "V",
            Rule::Positive,
            d.amplitude,
        )?,
        guard: cx.num(&t.guard, "powertalk.guard", "s", Rule::NonNegative, d.guard)?,
        target_pc: cx.num(
            &t.target_pc,
            "powertalk.target_pc",
            "",
            Rule::OpenUnit,
            d.target_pc,
        )?,
        discovery: cx.num(
            &t.discovery,
            "powertalk.discovery",
            "s",
            Rule::Positive,
            d.discovery,
        )?,
        noise: cx.num(&t.noise, "powertalk.noise", "V", Rule::NonNegative, d.noise)?,
        protocol: match t.protocol.as_ref().map(|p| *p.get_ref()) {
            None => d.protocol,
            Some(RawProtocol::Resilient) => Protocol::Resilient,
            Some(RawProtocol::Paper) => Protocol::Paper,
        },
        recovery_rounds: small_int(
            cx,
            &t.recovery_rounds,
            "powertalk.recovery_rounds",
            0,
            8,
            d.recovery_rounds,
        )?,
        recovery_window: small_int(
            cx,
            &t.recovery_window,
            "powertalk.recovery_window",
            2,
            10_000,
            d.recovery_window,
        )?,
        max_sources: small_int(
            cx,
            &t.max_sources,
            "powertalk.max_sources",
            1,
            256,
            d.max_sources,
        )?,
    };
    if dynamic && p.discovery >= control.tertiary_period {
        return Err(discovery_too_long(
            cx,
            t.discovery.as_ref(),
            tertiary_span,
            p.discovery,
            control,
        ));
    }
    Ok(p)
}

/// An integer key in `lo ..= hi`, or its default.
fn small_int(cx: &Cx<'_>, v: &Opt<i64>, key: &str, lo: u32, hi: u32, default: u32) -> Result<u32> {
    let Some(v) = v else {
        return Ok(default);
    };
    match u32::try_from(*v.get_ref()) {
        Ok(n) if (lo..=hi).contains(&n) => Ok(n),
        _ => Err(cx.err_at(
            v,
            key,
            format!("must be an integer in {lo} ..= {hi}, got {}", v.get_ref()),
        )),
    }
}

/// Under DVSSS, a power-talk symbol a bus can carry: a small deviation `a^pt ≤ 5 %·v_ref` of the
/// reference (the secondary control's own limit), a guard shorter than the symbol (the
/// samples after it carry the bit), and a CSMA slot of at least one sample T^pc (carrier
/// sensing reads samples; a slot of 1e-9 s made the paper protocol's runs crawl).
///
/// An error names the power-talk key; its line is that key's, else the `[powertalk]` table's
/// (where to add it), else that of the other value of the comparison (`grid.v_ref`,
/// `control.primary_period`, `powertalk.symbol`), one of which the file sets for the check to
/// fail.
fn symbol_physics(
    cx: &Cx<'_>,
    raw: Option<&Spanned<RawPowerTalk>>,
    p: &PowerTalk,
    (v_ref, v_ref_span): (f64, Option<Range<usize>>),
    (primary_period, primary_span): (f64, Option<Range<usize>>),
) -> Result<()> {
    let t = raw.map(|t| t.get_ref());
    let at = |key: &'static str,
              v: Option<&Spanned<f64>>,
              other: Option<Range<usize>>,
              message: String| {
        match v.map(|v| v.span()).or(raw.map(|t| t.span())).or(other) {
            Some(span) => cx.err(&span, key, message),
            None => ScenarioError::keyed(cx.origin, key, message),
        }
    };
    let limit = 0.05 * v_ref;
    if p.amplitude > limit {
        return Err(at(
            "powertalk.amplitude",
            t.and_then(|t| t.amplitude.as_ref()),
            v_ref_span,
            format!(
                "a^pt = {:?} V is more than 5 % of v_ref ({limit:?} V): a power-talk symbol is \
                 a small deviation of the reference",
                p.amplitude
            ),
        ));
    }
    if p.slot < primary_period {
        return Err(at(
            "powertalk.slot",
            t.and_then(|t| t.slot.as_ref()),
            primary_span,
            format!(
                "σ_s = {:?} s is shorter than one sample, control.primary_period = {:?} s: \
                 carrier sensing reads the samples of a slot",
                p.slot, primary_period
            ),
        ));
    }
    if p.guard >= p.symbol {
        return Err(at(
            "powertalk.guard",
            t.and_then(|t| t.guard.as_ref()),
            t.and_then(|t| t.symbol.as_ref()).map(|v| v.span()),
            format!(
                "τ = {:?} s is not shorter than the symbol period powertalk.symbol = {:?} s: \
                 the samples after the guard carry the bit",
                p.guard, p.symbol
            ),
        ));
    }
    Ok(())
}

fn discovery_too_long(
    cx: &Cx<'_>,
    at: Option<&Spanned<f64>>,
    tertiary_span: Option<Range<usize>>,
    discovery: f64,
    control: &Control,
) -> ScenarioError {
    let message = format!(
        "the neighbour discovery T^d = {discovery} s must be shorter than the tertiary period \
         control.tertiary_period = {} s: discovery and the power-talk channel run inside each \
         tertiary period",
        control.tertiary_period
    );
    match (at, tertiary_span) {
        (Some(v), _) => cx.err_at(v, "powertalk.discovery", message),
        (None, Some(span)) => cx.err(&span, "control.tertiary_period", message),
        (None, None) => ScenarioError::keyed(cx.origin, "powertalk.discovery", message),
    }
}
