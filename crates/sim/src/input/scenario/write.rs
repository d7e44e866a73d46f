//! The canonical TOML of a validated [`Scenario`]: every key written out, defaults included,
//! references by id, so that parsing it gives the same scenario back
//! (`Scenario::from_toml_str(&s.to_toml(), …) == Ok(s)`, tested on the case study, every
//! example and every event kind).
//!
//! Numbers are written in Rust's shortest round-trip form, so no value changes on the way.

use std::fmt::Write;

use super::{EventKind, Mode, Policy, Scenario, SecondaryForm};
use crate::keys::KeyWriter;

/// A TOML value in its canonical spelling.
fn value(x: impl Into<toml::Value>) -> String {
    x.into().to_string()
}

fn point(p: [f64; 2]) -> String {
    value(toml::Value::Array(vec![p[0].into(), p[1].into()]))
}

fn points(ps: &[[f64; 2]]) -> String {
    let items: Vec<String> = ps.iter().map(|&p| point(p)).collect();
    format!("[{}]", items.join(", "))
}

fn ids(list: impl IntoIterator<Item = u32>) -> String {
    let items: Vec<String> = list.into_iter().map(|id| id.to_string()).collect();
    format!("[{}]", items.join(", "))
}

/// The lines of one table, `key = value` each.
struct Out(String);

impl Out {
    fn header(&mut self, h: &str) {
        let _ = write!(self.0, "\n{h}\n");
    }

    fn raw(&mut self, key: &str, v: &str) {
        let _ = writeln!(self.0, "{key} = {v}");
    }

    fn num(&mut self, key: &str, x: f64) {
        self.raw(key, &value(x));
    }

    /// Numbers, one `key = value` line each, in order.
    fn nums(&mut self, keys: &[(&str, f64)]) {
        for &(key, x) in keys {
            self.num(key, x);
        }
    }

    fn int(&mut self, key: &str, x: u64) {
        self.raw(key, &x.to_string());
    }

    fn bool(&mut self, key: &str, x: bool) {
        self.raw(key, if x { "true" } else { "false" });
    }

    fn str(&mut self, key: &str, x: &str) {
        self.raw(key, &value(x));
    }
}

/// An attack event's keys, as its declaration writes them ([`crate::keys::KeySet::write`]):
/// DERs and buses by id.
struct EventKeys<'a> {
    o: &'a mut Out,
    scenario: &'a Scenario,
}

impl KeyWriter for EventKeys<'_> {
    fn num(&mut self, key: &str, x: f64) {
        self.o.num(key, x);
    }

    fn point(&mut self, key: &str, p: [f64; 2]) {
        self.o.raw(key, &point(p));
    }

    fn points(&mut self, key: &str, ps: &[[f64; 2]]) {
        self.o.raw(key, &points(ps));
    }

    fn str(&mut self, key: &str, s: &str) {
        self.o.str(key, s);
    }

    fn der(&mut self, key: &str, der: usize) {
        self.o.int(key, self.scenario.ders[der].id.into());
    }

    fn ders(&mut self, key: &str, ders: &[usize]) {
        let list = ids(ders.iter().map(|&u| self.scenario.ders[u].id));
        self.o.raw(key, &list);
    }

    fn bus(&mut self, key: &str, bus: usize) {
        self.o.str(key, &self.scenario.grid.buses[bus].id);
    }
}

fn mode(m: Mode) -> &'static str {
    match m {
        Mode::Auto => "auto",
        Mode::Vsc => "vsc",
        Mode::Csc => "csc",
    }
}

impl Scenario {
    /// The scenario as TOML with every key explicit (see the module doc): the canonical form,
    /// which parses back to the very same scenario.
    pub fn to_toml(&self) -> String {
        let mut o = Out(String::new());
        o.str("name", &self.name);
        o.int("seed", self.seed);

        let g = &self.grid;
        o.header("[grid]");
        o.num("v_ref", g.v_ref);
        for b in &g.buses {
            o.header("[[grid.bus]]");
            o.str("id", &b.id);
            o.num("capacitance", b.capacitance);
        }
        let bus = |i: usize| g.buses[i].id.as_str();
        for l in &g.lines {
            o.header("[[grid.line]]");
            o.str("from", bus(l.from));
            o.str("to", bus(l.to));
            o.num("resistance", l.resistance);
            o.num("inductance", l.inductance);
        }

        for d in &self.ders {
            o.header("[[der]]");
            o.int("id", d.id.into());
            o.raw("position", &point(d.position));
            o.num("capacity", d.capacity);
            o.num("rating", d.rating);
            o.str("bus", bus(d.bus));
            o.num("droop", d.droop);
            o.str("mode", mode(d.mode));
            o.bool("online", d.online);
        }
        for l in &self.loads {
            o.header("[[load]]");
            o.str("id", &l.id);
            o.str("bus", bus(l.bus));
            o.num("power", l.power);
        }

        o.header("[demand]");
        o.num("mean", self.demand.mean);
        o.num("std", self.demand.std);
        if let Some(gen_) = &self.generation {
            o.header("[generation]");
            o.num("min", gen_.min);
            o.num("max", gen_.max);
        }

        let s = &self.selection;
        o.header("[selection]");
        o.num("p_abs", s.p_abs);
        o.str(
            "policy",
            match s.policy {
                Policy::Dynamic => "dynamic",
                Policy::Static => "static",
            },
        );
        if let Some(set) = &s.static_set {
            o.raw("static", &ids(set.iter().copied()));
        }
        o.bool("robust", s.robust);

        o.header("[wireless]");
        o.num("range", self.wireless.range);
        o.num("loss", self.wireless.loss);

        let sec = &self.security;
        o.header("[security]");
        o.bool("authentication", sec.authentication);
        o.str("secret", &sec.secret);
        o.int("trim", sec.trim as u64);
        o.num("plausibility", sec.plausibility);
        o.int("frame_tag", sec.frame_tag as u64);
        o.bool("claims", sec.claims);
        o.bool("exclude_flagged", sec.exclude_flagged);

        let c = &self.control;
        o.header("[control]");
        o.bool("secondary", c.secondary);
        o.nums(&[
            ("droop", c.droop),
            ("primary_period", c.primary_period),
            ("secondary_period", c.secondary_period),
            ("tertiary_period", c.tertiary_period),
            ("kp_primary", c.kp_primary),
            ("ki_primary", c.ki_primary),
            ("kp_v", c.kp_v),
            ("ki_v", c.ki_v),
            ("kp_i", c.kp_i),
            ("ki_i", c.ki_i),
            ("current_filter", c.current_filter),
        ]);
        o.str(
            "secondary_form",
            match c.secondary_form {
                SecondaryForm::Consistent => "consistent",
                SecondaryForm::Paper => "paper",
            },
        );

        let p = &self.powertalk;
        o.header("[powertalk]");
        o.num("slot", p.slot);
        o.int("bits", p.bits.into());
        o.num("symbol", p.symbol);
        o.num("amplitude", p.amplitude);
        o.num("guard", p.guard);
        o.num("target_pc", p.target_pc);
        o.num("discovery", p.discovery);
        o.num("noise", p.noise);
        o.str("protocol", p.protocol.as_str());
        o.int("recovery_rounds", p.recovery_rounds.into());
        o.int("recovery_window", p.recovery_window.into());
        o.int("max_sources", p.max_sources.into());

        o.header("[run]");
        o.num("duration", self.run.duration);

        for e in &self.events {
            o.header("[[event]]");
            self.write_event(&mut o, e.at, &e.kind);
        }
        o.0
    }

    /// One `[[event]]` table's keys.
    fn write_event(&self, o: &mut Out, at: f64, kind: &EventKind) {
        let der = |u: usize| u64::from(self.ders[u].id);
        o.num("at", at);
        match kind {
            EventKind::Load { load, power } => {
                o.str("kind", "load");
                o.str("load", &self.loads[*load].id);
                o.num("power", *power);
            }
            EventKind::Trip { der: u } => {
                o.str("kind", "trip");
                o.int("der", der(*u));
            }
            EventKind::Join { der: u } => {
                o.str("kind", "join");
                o.int("der", der(*u));
            }
            EventKind::Attack(spec) => {
                o.str("kind", spec.kind());
                spec.write_keys(&mut EventKeys { o, scenario: self });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn round_trip(s: &Scenario, origin: &str) {
        let text = s.to_toml();
        let back = Scenario::from_toml_str(&text, origin)
            .unwrap_or_else(|e| panic!("{origin}: the canonical TOML does not parse: {e}\n{text}"));
        assert_eq!(
            &back, s,
            "{origin}: the round trip changed the scenario\n{text}"
        );
        // canonical: writing it again gives the same text
        assert_eq!(back.to_toml(), text, "{origin}");
    }

    #[test]
    fn case_study_round_trips() {
        round_trip(&Scenario::case_study(), "case_study.toml");
    }

    #[test]
    fn every_example_and_fixture_round_trips() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut n = 0;
        for dir in [root.join("../../examples"), root.join("tests/fixtures")] {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.extension().is_some_and(|e| e == "toml") {
                    let s = Scenario::from_path(&path).unwrap();
                    round_trip(&s, &path.display().to_string());
                    n += 1;
                }
            }
        }
        assert!(n >= 2, "found {n} scenario files");
    }

    /// Every event kind and every optional key of each.
    const EVERY_EVENT: &str = include_str!("../../../tests/fixtures/every-event.toml");

    #[test]
    fn every_event_kind_round_trips() {
        let s = Scenario::from_toml_str(EVERY_EVENT, "every-event.toml").unwrap();
        assert_eq!(s.events.len(), 15);
        round_trip(&s, "every-event.toml");
        // with the static policy and the paper's protocol as well
        let text = format!(
            "{}\n[powertalk]\nprotocol = \"paper\"\n",
            EVERY_EVENT.replace("[selection]\n", "[selection]\npolicy = \"static\"\n")
        );
        let s = Scenario::from_toml_str(&text, "every-event-static.toml").unwrap();
        assert_eq!(s.selection.policy, Policy::Static);
        round_trip(&s, "every-event-static.toml");
    }

    #[test]
    fn strings_are_escaped() {
        let mut s = Scenario::case_study();
        s.name = "a \"quoted\" name\\ with\nnewline and é".to_owned();
        s.security.secret = "'single' \t tab".to_owned();
        round_trip(&s, "escaped");
    }
}
