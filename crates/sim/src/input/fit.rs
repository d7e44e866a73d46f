//! The power-talk channel's fit in the tertiary period: under DVSSS with the resilient
//! protocol, the worst-case channel ([`ptch::resilient_of`]: every recovery round, the
//! announcements, a repair and a cut-off report) must end within T^tc − T^d, after the
//! discovery, or the next period would cut it short.
//!
//! A check of its own, apart from validation, for what runs the channel: the world's setup
//! refuses a DVSSS run whose channel does not fit ([`misfit`]), so no caller can start one,
//! and a command with a file reports it first at the file's line ([`Validated::check_channel`],
//! [`check`]). What runs no channel (`sdmg select`, `sdmg ptch --scenario`) takes any valid
//! layout and shows a misfit as a warning ([`Validated::warn_channel`]) or in its report.

use crate::ptch;
use crate::scenario::{
    Policy, Protocol, Scenario, ScenarioError, ScenarioWarning, Site, Validated,
};

/// Why a scenario's channel cannot run within its tertiary period.
#[derive(Clone, Debug, PartialEq)]
pub struct Misfit {
    /// Whether it is too long or cannot be dimensioned at all.
    pub kind: MisfitKind,
    /// What the channel is made of and what to change.
    pub message: String,
}

/// The two ways a channel does not fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MisfitKind {
    /// Its worst case ends after T^tc − T^d: the tertiary period (or the discovery) is to
    /// change.
    TooLong,
    /// The `[powertalk]` parameters give no channel.
    Undimensioned,
}

/// The misfit of `scenario`'s channel; `None` when it fits or when the scenario runs none
/// that is dimensioned once (the static policy; the paper protocol, dimensioned each period
/// for the DERs heard).
pub fn misfit(scenario: &Scenario) -> Option<Misfit> {
    match scenario.selection.policy {
        Policy::Dynamic => dvsss_misfit(scenario),
        Policy::Static => None,
    }
}

/// The misfit of `scenario`'s channel when it runs DVSSS whatever its policy (an experiment
/// that runs a DVSSS variant of a static scenario); `None` when it fits.
pub fn dvsss_misfit(scenario: &Scenario) -> Option<Misfit> {
    if scenario.powertalk.protocol != Protocol::Resilient {
        return paper_misfit(scenario);
    }
    let r = match ptch::resilient_of(scenario) {
        Ok(r) => r,
        Err(e) => {
            return Some(Misfit {
                kind: MisfitKind::Undimensioned,
                message: format!("the power-talk channel cannot be dimensioned: {e}"),
            });
        }
    };
    // With a tag on every claim (`[security] frame_tag`), the tagged channel is the one run.
    let (fits, needed, t_round, t_repair) = match &r.tag {
        Some(t) => (t.fits, t.needed, t.t_round, t.t_repair),
        None => (r.fit.fits, r.fit.needed, r.t_round, r.t_repair),
    };
    if fits {
        return None;
    }
    let tag = match scenario.security.frame_tag {
        0 => String::new(),
        b => format!(", claims with a tag of security.frame_tag = {b} symbols"),
    };
    Some(Misfit {
        kind: MisfitKind::TooLong,
        message: format!(
            "the resilient power-talk channel of {u} DERs lasts {needed:.3} s (settling, \
             baseline, a main round of {u} claim slots of {:.4} s, {} recovery rounds of \
             {t_round:.3} s, announcements in {u} slots, a repair of {t_repair:.3} s, a \
             cut-off report of {:.3} s{tag}), more than control.tertiary_period − \
             powertalk.discovery = {:.3} s: lengthen the tertiary period, shorten the \
             discovery or powertalk.symbol, lower the recovery, or set protocol = \"paper\"",
            r.claim_slot,
            r.rounds,
            r.t_report,
            r.fit.budget,
            u = r.ders,
        ),
    })
}

/// The paper protocol's channel, dimensioned each period for the DERs heard: at least the
/// online ones at t = 0.
fn paper_misfit(scenario: &Scenario) -> Option<Misfit> {
    use crate::scenario::powertalk::{paper_channel_time, paper_layout};
    let (p, control) = (&scenario.powertalk, &scenario.control);
    let u = scenario.ders.iter().filter(|d| d.online).count().max(1);
    let layout = match paper_layout(p, u) {
        Ok(l) => l,
        Err(e) => {
            return Some(Misfit {
                kind: MisfitKind::Undimensioned,
                message: format!("the power-talk channel cannot be dimensioned: {e}"),
            });
        }
    };
    let needed = paper_channel_time(p, &layout);
    let budget = control.tertiary_period - p.discovery;
    (needed > budget).then(|| Misfit {
        kind: MisfitKind::TooLong,
        message: format!(
            "the paper's power-talk channel of {u} DERs lasts {needed:.3} s (settling, \
             baseline, contention {:.3} s over B = {} slots, token phase {:.3} s), more than \
             control.tertiary_period − powertalk.discovery = {budget:.3} s: lengthen the \
             tertiary period, shorten the discovery, lower powertalk.target_pc",
            layout.t_contention, layout.backoff_window, layout.t_contention_free,
        ),
    })
}

/// `scenario`'s channel checked against its tertiary period; a misfit is an error at the
/// file's line of `site`, as validation reports one.
pub fn check(scenario: &Scenario, site: &Site) -> Result<(), ScenarioError> {
    misfit(scenario).map_or(Ok(()), |m| Err(site.error(&m)))
}

/// As [`check`], for a run of `scenario` under DVSSS whatever its policy ([`dvsss_misfit`]).
pub fn check_dvsss(scenario: &Scenario, site: &Site) -> Result<(), ScenarioError> {
    dvsss_misfit(scenario).map_or(Ok(()), |m| Err(site.error(&m)))
}

impl Validated {
    /// Its channel checked against its tertiary period ([`check`]): what a DVSSS run needs.
    pub fn check_channel(&self) -> Result<(), ScenarioError> {
        check(&self.scenario, &self.site)
    }

    /// Adds a misfit of its channel to its warnings ([`warning`]), for a command that runs
    /// no channel.
    pub fn warn_channel(&mut self) {
        self.warnings.extend(warning(&self.scenario, &self.site));
    }
}

/// A misfit of `scenario`'s channel as a warning at the file's line of `site` (line 1 when
/// the site has none), for what runs no channel.
pub fn warning(scenario: &Scenario, site: &Site) -> Option<ScenarioWarning> {
    let m = misfit(scenario)?;
    let (at, key) = site.place(&m);
    Some(ScenarioWarning {
        origin: site.origin.clone(),
        line: at.map_or(1, |at| site.line_at(at)),
        key: key.to_owned(),
        message: m.message,
    })
}

impl Site {
    /// Where `m` points (a byte offset, when the file has one) and the key it names.
    fn place(&self, m: &Misfit) -> (Option<usize>, &'static str) {
        match m.kind {
            MisfitKind::Undimensioned => (self.powertalk.or(self.fallback), "powertalk"),
            MisfitKind::TooLong => match (self.tertiary, self.discovery) {
                (Some(at), _) => (Some(at), "control.tertiary_period"),
                (None, Some(at)) => (Some(at), "powertalk.discovery"),
                (None, None) => (self.fallback, "control.tertiary_period"),
            },
        }
    }

    /// `m` as an error at its place.
    fn error(&self, m: &Misfit) -> ScenarioError {
        match self.place(m) {
            (Some(at), key) => ScenarioError::at(
                &self.origin,
                &self.text,
                crate::keys::ErrorKind::Invalid,
                at,
                Some(key.to_owned()),
                m.message.clone(),
            ),
            (None, key) => ScenarioError::keyed(&self.origin, key, m.message.clone()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Fourteen DERs (lines 1–56): their channel needs more than the default 10 s.
    fn fourteen(more: &str) -> Validated {
        let ders: String = (1..=14)
            .map(|id| format!("[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = 1000\n"))
            .collect();
        Validated::from_toml_str(&format!("{ders}{more}"), "f.toml").expect("valid")
    }

    #[test]
    fn a_misfit_names_the_value_to_change_and_its_warning_the_same_line() {
        // No tertiary period in the file: the discovery, the other side of the budget.
        let mut v = fourteen("[powertalk]\ndiscovery = 10.0\n");
        let e = v.check_channel().unwrap_err();
        assert_eq!(
            (e.key(), e.line(), e.column()),
            (Some("powertalk.discovery"), Some(58), Some(13))
        );
        v.warn_channel();
        let w = v.warnings.last().expect("a warning");
        assert_eq!((w.key.as_str(), w.line), ("powertalk.discovery", 58));
        assert_eq!(w.message, e.message());
        // A tertiary period in the file is named before the discovery.
        let e = fourteen("[control]\ntertiary_period = 20.0\n[powertalk]\ndiscovery = 10.0\n")
            .check_channel()
            .unwrap_err();
        assert_eq!(
            (e.key(), e.line()),
            (Some("control.tertiary_period"), Some(58))
        );
        // Long enough periods fit, and leave no warning.
        let mut v = fourteen("[control]\ntertiary_period = 30.0\n");
        assert_eq!(v.check_channel(), Ok(()));
        v.warn_channel();
        assert!(v.warnings.is_empty());
    }

    #[test]
    fn only_a_resilient_channel_run_by_dvsss_is_checked() {
        let v = fourteen("[selection]\npolicy = \"static\"\nstatic = [1]\n");
        assert_eq!(misfit(&v.scenario), None);
        assert_eq!(v.check_channel(), Ok(()));
        // An experiment that runs it under DVSSS all the same checks it.
        assert_eq!(
            dvsss_misfit(&v.scenario).map(|m| m.kind),
            Some(MisfitKind::TooLong)
        );
        assert!(check_dvsss(&v.scenario, &v.site).is_err());
        let paper = fourteen("[powertalk]\nprotocol = \"paper\"\n");
        assert_eq!(dvsss_misfit(&paper.scenario), None);
    }

    #[test]
    fn a_scenario_without_a_file_is_named_by_its_key() {
        let v = fourteen("");
        let e = check(&v.scenario, &Site::unplaced("<code>")).unwrap_err();
        assert_eq!(
            (e.origin(), e.key(), e.line()),
            ("<code>", Some("control.tertiary_period"), None)
        );
        let w = warning(&v.scenario, &Site::unplaced("<code>")).expect("a warning");
        assert_eq!((w.line, w.key.as_str()), (1, "control.tertiary_period"));
    }
}
