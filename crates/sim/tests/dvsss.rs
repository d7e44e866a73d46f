//! DVSSS in the loop: neighbour discovery over the wireless channel, the power-talk channel
//! over the simulated bus, the selection on each DER's decoded view, and the mode switch.

mod common;
use common::{SOLE_VSC, edit, simulate_every};
use sdmg_agent::agent::{WATCHDOG_BAND, WATCHDOG_TIME};
use sdmg_sim::scenario::{Policy, Scenario};
use sdmg_sim::summary::Summary;
use sdmg_sim::wireless::unit_disk_links;
use sdmg_sim::{Options, run};

fn simulate(s: &Scenario) -> (Summary, String) {
    simulate_every(s, Options::default().record_every)
}

/// Is `set` connected in the graph of `links` (id pairs)?
fn connected(set: &[u32], links: &[(u32, u32)]) -> bool {
    let Some(&first) = set.first() else {
        return false;
    };
    let mut seen = vec![first];
    let mut stack = vec![first];
    while let Some(v) = stack.pop() {
        for &(a, b) in links {
            for (x, y) in [(a, b), (b, a)] {
                if x == v && set.contains(&y) && !seen.contains(&y) {
                    seen.push(y);
                    stack.push(y);
                }
            }
        }
    }
    seen.len() == set.len()
}

/// Every row of the time series has at least one online DER in VSC mode.
fn always_a_vsc(csv: &str) -> bool {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let modes: Vec<usize> = (0..header.len())
        .filter(|&c| header[c].starts_with("mode_"))
        .collect();
    lines.all(|row| {
        let cells: Vec<&str> = row.split(',').collect();
        modes.iter().any(|&c| cells[c] == "vsc")
    })
}

#[test]
fn case_study_dynamic_routes_around_the_jammer() {
    let s = Scenario::case_study();
    assert_eq!(s.selection.policy, Policy::Dynamic);
    let (dynamic, csv) = simulate(&s);
    // The jammed graph: DER 2 (inside the jammer's disk from 5 s on) has no links.
    let ids: Vec<u32> = s.ders.iter().map(|d| d.id).collect();
    let jammed: Vec<(u32, u32)> = unit_disk_links(&s.positions(), s.wireless.range)
        .into_iter()
        .map(|(a, b)| (ids[a], ids[b]))
        .filter(|&(a, b)| a != 2 && b != 2)
        .collect();
    assert_eq!(dynamic.periods.len(), 3);
    for p in &dynamic.periods {
        // Every selection here comes after the jammer started (the first PTCh is at 10 s).
        let ptch = p.ptch.expect("a power-talk channel in every period");
        assert!(ptch.start >= 5.0 + 1.0);
        assert_eq!(p.agreed, Some(true), "period {}", p.index + 1);
        assert!(!p.vsc.contains(&2), "period {}: {:?}", p.index + 1, p.vsc);
        assert!(
            connected(&p.vsc, &jammed),
            "period {}: {:?}",
            p.index + 1,
            p.vsc
        );
        let j = p.j_sc.unwrap();
        assert!(j < 0.1, "period {}: J^sc = {j} A", p.index + 1);
        // Each DER decoded its view from its own samples; they all agree on the set.
        let views = p.views.as_ref().unwrap();
        assert_eq!(views.0.len(), 9);
        for (_, v) in &views.0 {
            assert!(v.complete);
            assert_eq!(v.selected.as_deref(), Some(&p.vsc[..]));
        }
    }
    // The first DVSSS replaces the jammed {1, 2, 4, 5} by {1, 4, 5, 7}, as in the paper.
    assert_eq!(dynamic.periods[0].vsc, [1, 4, 5, 7]);
    assert!(always_a_vsc(&csv));

    let mut fixed = s.clone();
    fixed.selection.policy = Policy::Static;
    let (stat, _) = simulate(&fixed);
    // The static set does not share (J^sc ≥ 0.1 A, the campaign's threshold, in every period:
    // 0.97, 1.89 and 0.18 A, docs/model.md "Cascaded anti-windup").
    for p in &stat.periods {
        assert!(
            p.j_sc.unwrap() >= 0.1,
            "static period {}: {:?}",
            p.index + 1,
            p.j_sc
        );
    }
}

/// The case study over one 20 s period, its jammer from `at` [s] on the disk of `radius` [m]
/// around `center` [m] (the case study's: from 5 s, 60 m around (170, −40)), and the load
/// stepped to `load` [W] at 18 s if given.
fn one_period_jammed(at: f64, center: [f64; 2], radius: f64, load: Option<f64>) -> Scenario {
    let mut text = edit(
        sdmg_sim::scenario::CASE_STUDY,
        "at = 5.0\nkind = \"jam\"\ncenter = [170.0, -40.0]       # [m]\nradius = 60.0",
        &format!(
            "at = {at:?}\nkind = \"jam\"\ncenter = [{:?}, {:?}]\nradius = {radius:?}",
            center[0], center[1]
        ),
    );
    if let Some(power) = load {
        text += &format!(
            "\n[[event]]\nat = 18.0\nkind = \"load\"\nload = \"pcc\"\npower = {power:?}\n"
        );
    }
    let mut s = Scenario::from_toml_str(&text, "case_study.toml").unwrap();
    s.run.duration = 20.0;
    s
}

/// The case study's jammer moved to 12 s, after discovery (10 s), during the first channel:
/// discovery saw DER 2 linked to DERs 1 and 5. Resilient: DER 2 hears no hello for the
/// neighbour timeout by the channel's end and says so in the cut-off report; every DER drops
/// its links and selects {1, 4, 5, 7}, as when the jammer starts before discovery (J^sc <
/// 0.1 A). Paper protocol (no report): the set keeps DER 2, cut off (J^sc 0.34 A with the
/// resilient protocol before the report).
#[test]
fn a_der_jammed_during_the_channel_reports_itself_cut_off() {
    let mut s = one_period_jammed(12.0, [170.0, -40.0], 60.0, None);
    let (resilient, _) = simulate(&s);
    let p = &resilient.periods[0];
    assert_eq!(p.agreed, Some(true));
    let views = p.views.as_ref().unwrap();
    assert_eq!(views.get("2").unwrap().neighbours, [1, 5]);
    for (id, v) in &views.0 {
        assert_eq!(v.cut_off, [2], "DER {id}");
        assert!(v.edges.iter().all(|e| !e.contains(&2)), "DER {id}");
    }
    assert_eq!(p.vsc, [1, 4, 5, 7]);
    assert!(p.j_sc.unwrap() < 0.1, "J^sc = {:?}", p.j_sc);

    s.powertalk.protocol = sdmg_sim::scenario::Protocol::Paper;
    let (paper, _) = simulate(&s);
    assert!(paper.periods[0].vsc.contains(&2));
}

/// A jammer that starts after the channel (17 s, the first channel ends at 16 s) cuts DER 2
/// off from the set {1, 2, 4, 5, 7} it was just put in, and the load steps from 17.3 to
/// 20 kW at 18 s. Resilient: after T^cut without a packet from another VSC, DER 2 leaves the
/// set (the rest, {4, 5}, beyond DER 2's links to 1 and 7, can hold the bus) and the other
/// four share the load step: J^sc < 0.1 A at 20 s (0.016 A; 0.91 A before the rule). Paper
/// protocol: DER 2 stays a VSC and takes its part of the step without the others' states
/// (J^sc ≥ 0.1 A).
#[test]
fn a_vsc_cut_off_after_the_decision_leaves_the_set() {
    let mut s = one_period_jammed(17.0, [170.0, -40.0], 60.0, Some(20_000.0));
    let (resilient, _) = simulate(&s);
    let p = &resilient.periods[0];
    assert_eq!(p.agreed, Some(true));
    assert_eq!(p.decision.as_ref().unwrap().vsc, [1, 2, 4, 5, 7]);
    assert_eq!(p.stepped_down, [2]);
    assert_eq!(p.vsc, [1, 4, 5, 7]);
    assert!(p.j_sc.unwrap() < 0.1, "J^sc = {:?}", p.j_sc);

    s.powertalk.protocol = sdmg_sim::scenario::Protocol::Paper;
    let (paper, _) = simulate(&s);
    let p = &paper.periods[0];
    assert!(p.decision.as_ref().unwrap().vsc.contains(&2));
    assert!(p.stepped_down.is_empty());
    assert!(p.vsc.contains(&2));
    assert!(p.j_sc.unwrap() >= 0.1, "J^sc = {:?}", p.j_sc);
}

/// The same with a jammer over the whole grid: every member of {1, 2, 4, 5, 7} is cut off.
/// Each leaves only if the members beyond its own links can hold the bus, and the anchor,
/// DER 5 (the largest capacity of the set, 3.9 kW), never does: the set keeps voltage
/// sources and no CSC has to take the bus over.
#[test]
fn a_jammer_over_the_whole_set_leaves_its_anchor() {
    let s = one_period_jammed(17.0, [170.0, -40.0], 2000.0, None);
    let (summary, csv) = simulate(&s);
    let p = &summary.periods[0];
    assert_eq!(p.decision.as_ref().unwrap().vsc, [1, 2, 4, 5, 7]);
    let set = &p.decision.as_ref().unwrap().vsc;
    let capacity = |id: &u32| *p.capacity.get(&id.to_string()).unwrap();
    let anchor = set
        .iter()
        .max_by(|a, b| capacity(a).total_cmp(&capacity(b)))
        .unwrap();
    assert_eq!(*anchor, 5);
    assert!(!p.stepped_down.is_empty() && !p.stepped_down.contains(&5));
    assert!(p.vsc.contains(&5));
    assert!(p.takeovers.is_empty());
    assert!(always_a_vsc(&csv));
}

/// Whatever a jammer that starts after the first channel covers, the set keeps a voltage
/// source and no CSC has to take the bus over: 40 jammers on a 5 × 8 grid of centres over the
/// case study's area, radius 0.2–2 × the range, from 16.5 s (after the channel), with a load
/// step to 20 kW at 18 s; 20 s runs. Under 15 of them a cut-off VSC leaves its set (at least
/// 10 are asked for, so that the rule is exercised).
#[test]
fn no_jammer_after_the_channel_leaves_the_grid_without_a_voltage_source() {
    let mut left = 0;
    for k in 0..40 {
        let (x, y) = (
            -150.0 + 150.0 * f64::from(k % 5),
            -100.0 + 80.0 * f64::from(k / 5),
        );
        let radius = 35.0 + 45.0 * f64::from(k % 8);
        let s = one_period_jammed(16.5, [x, y], radius, Some(20_000.0));
        let (summary, csv) = simulate(&s);
        let p = &summary.periods[0];
        assert!(always_a_vsc(&csv), "jammer {k} at ({x}, {y}), {radius} m");
        assert!(p.takeovers.is_empty(), "jammer {k}: {:?}", p.takeovers);
        assert!(!p.vsc.is_empty());
        left += usize::from(!p.stepped_down.is_empty());
    }
    assert!(left >= 10, "{left} of 40 jammers had a VSC leave its set");
}

#[test]
fn the_power_talk_symbols_are_on_the_bus() {
    let s = Scenario::case_study();
    let (summary, csv) = simulate(&s);
    let ptch = summary.periods[0].ptch.unwrap();
    let v: Vec<(f64, f64)> = csv
        .lines()
        .skip(1)
        .map(|r| {
            let mut c = r.split(',');
            (
                c.next().unwrap().parse().unwrap(),
                c.next().unwrap().parse().unwrap(),
            )
        })
        .collect();
    let window = |from: f64, to: f64| -> Vec<f64> {
        v.iter()
            .filter(|(t, _)| *t >= from && *t < to)
            .map(|(_, x)| *x)
            .collect()
    };
    // Steady before the channel's contention phase starts, deviations of a^pt/V during it.
    let before = window(ptch.start + 0.11, ptch.start + 0.12);
    let during = window(ptch.start + 0.2, ptch.start + ptch.duration - 0.1);
    let base = before.iter().sum::<f64>() / before.len() as f64;
    let swing = during.iter().map(|x| (x - base).abs()).fold(0.0, f64::max);
    assert!(swing > 0.08 && swing < 1.0, "power-talk swing {swing} V");
}

/// Noise well above the design point makes the paper protocol's carrier sensing err (its two
/// samples per slot are not dimensioned for the noise; the resilient protocol lengthens its
/// sensing window with the noise and agrees), so the DERs' views differ.
#[test]
fn disagreeing_views_never_leave_the_grid_without_a_vsc() {
    let mut s = Scenario::case_study();
    s.powertalk.protocol = sdmg_sim::scenario::Protocol::Paper;
    s.powertalk.noise = 0.06;
    let mut disagreements = 0;
    for seed in 1..=3 {
        s.seed = seed;
        let (summary, csv) = simulate(&s);
        disagreements += summary
            .periods
            .iter()
            .filter(|p| p.agreed == Some(false))
            .count();
        assert!(always_a_vsc(&csv), "seed {seed}: a row without any VSC");
        for p in &summary.periods {
            assert!(!p.vsc.is_empty(), "seed {seed} period {}", p.index + 1);
        }
        let v_min = csv
            .lines()
            .skip(1)
            .map(|r| r.split(',').nth(1).unwrap().parse::<f64>().unwrap())
            .fold(f64::INFINITY, f64::min);
        assert!(v_min > 0.95 * 380.0, "seed {seed}: bus fell to {v_min} V");
    }
    assert!(disagreements > 0, "the test must force disagreeing views");
}

/// A joiner, and a DER that trips: plug and play through the contention phase.
#[test]
fn trips_and_joins() {
    let mut text = sdmg_sim::scenario::CASE_STUDY.replace(
        "# mode = \"csc\"                # would force DER 9 to stay a current source\n\
         # online = false              # would keep it off until a `join` event",
        "online = false",
    );
    text.push_str(
        "\n[[event]]\nat = 17.0\nkind = \"join\"\nder = 9\n\
         \n[[event]]\nat = 36.0\nkind = \"trip\"\nder = 4\n",
    );
    let s = Scenario::from_toml_str(&text, "plug.toml").unwrap();
    assert!(!s.ders[8].online);
    let (summary, csv) = simulate(&s);
    let roster = |k: usize, der: &str| -> Vec<String> {
        let views = summary.periods[k].views.as_ref().unwrap();
        views
            .get(der)
            .unwrap()
            .roster
            .0
            .iter()
            .map(|(id, _)| id.clone())
            .collect()
    };
    // Period 1 (0–20 s): DER 9 is not there yet; it joins at 17 s and is heard from period 2.
    assert!(!roster(0, "1").contains(&"9".to_string()));
    assert!(roster(1, "1").contains(&"9".to_string()));
    // DER 4 trips at 36 s (the load is 12.5 kW then, within what the others can supply):
    // absent from every view and set chosen from period 3 on.
    for k in 2..3 {
        assert!(!summary.periods[k].vsc.contains(&4), "period {}", k + 1);
        assert!(
            !roster(k, "1").contains(&"4".to_string()),
            "period {}",
            k + 1
        );
        assert!(
            summary.periods[k]
                .views
                .as_ref()
                .unwrap()
                .get("4")
                .is_none()
        );
    }
    assert_eq!(
        summary.final_state.der_mode.get("4").map(String::as_str),
        Some("off")
    );
    // The bus stays within ±5 % of v_ref throughout.
    for row in csv.lines().skip(1) {
        let v: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
        assert!((v - 380.0).abs() < 0.05 * 380.0, "{row}");
    }
    assert!(always_a_vsc(&csv));
}

/// The run of the case study with DER 9 doing `kind` ("join", offline until then, or "trip")
/// at 13 s: after checking that period 1's power-talk channel ends and runs at 13 s, and that
/// DERs 1 to 8 decided in it without DER 9.
fn during_the_first_channel(kind: &str) -> (Summary, String) {
    let mut text = sdmg_sim::scenario::CASE_STUDY.to_owned();
    if kind == "join" {
        text = edit(
            &text,
            "# online = false              # would keep it off until a `join` event",
            "online = false",
        );
    }
    let event = format!("[[event]]\nat = 13.0\nkind = \"{kind}\"\nder = 9\n# Other kinds");
    let text = edit(&text, "# Other kinds", &event);
    let (summary, csv) = simulate(&Scenario::from_toml_str(&text, "der9.toml").unwrap());
    let first = &summary.periods[0];
    let ptch = first.ptch.expect("period 1's channel ends");
    assert!(
        ptch.start < 13.0 && 13.0 < ptch.start + ptch.duration,
        "DER 9's event inside the channel: {ptch:?}"
    );
    let views = first.views.as_ref().expect("period 1's views");
    let deciders: Vec<&str> = views.0.iter().map(|(id, _)| id.as_str()).collect();
    assert_eq!(deciders, ["1", "2", "3", "4", "5", "6", "7", "8"]);
    (summary, csv)
}

/// A DER that joins while the power-talk channel runs takes no part in it: the DERs that
/// started the channel still end it and decide, and the joiner is heard from the next period.
#[test]
fn a_joiner_during_the_channel_takes_part_from_the_next_period() {
    let (summary, csv) = during_the_first_channel("join");
    let first = &summary.periods[0];
    assert_eq!(first.agreed, Some(true));
    assert_eq!(first.missing.as_deref(), Some(&[][..]));
    let views = first.views.as_ref().expect("period 1's views");
    for (id, v) in &views.0 {
        assert!(v.roster.get("9").is_none(), "DER {id} decoded DER 9");
    }
    assert_eq!(
        first.online.as_deref(),
        Some(&[1, 2, 3, 4, 5, 6, 7, 8, 9][..])
    );
    // The decision is the DERs that chose VSC; nothing changed it before the period's end.
    let chose: Vec<u32> = views
        .0
        .iter()
        .filter(|(_, v)| v.mode == "vsc")
        .map(|(id, _)| id.parse().unwrap())
        .collect();
    let decision = first.decision.as_ref().expect("period 1's decision");
    assert_eq!(decision.vsc, chose);
    assert_eq!(first.vsc, chose);
    assert!(first.takeovers.is_empty());
    // Period 2: DER 9 takes part, and every DER decodes it.
    let views = summary.periods[1].views.as_ref().expect("period 2's views");
    assert_eq!(views.0.len(), 9);
    for (id, v) in &views.0 {
        assert!(v.roster.get("9").is_some(), "DER {id} did not decode DER 9");
    }
    assert!(always_a_vsc(&csv));
}

/// A DER that trips while the power-talk channel runs, before deciding, is not waited for: the
/// others end the channel and decide without it.
#[test]
fn a_der_that_trips_during_the_channel_is_not_waited_for() {
    let (summary, _) = during_the_first_channel("trip");
    let first = &summary.periods[0];
    assert!(first.agreed.is_some() && first.decision.is_some());
    assert_eq!(first.online.as_deref(), Some(&[1, 2, 3, 4, 5, 6, 7, 8][..]));
}

/// The only VSC trips: the CSCs see the voltage run away and take over until the next
/// selection.
#[test]
fn a_tripped_sole_vsc_is_replaced_at_once() {
    let s = Scenario::from_toml_str(SOLE_VSC, "sole.toml").unwrap();
    let mut csv = Vec::new();
    let every_sample = Options { record_every: 1e-4 };
    let summary = run(&s, &every_sample, &mut csv, &mut |_, _| {}).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let (mut out, mut takeover) = (None, None);
    for row in csv.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        let (t, v): (f64, f64) = (cells[0].parse().unwrap(), cells[1].parse().unwrap());
        assert!((v - 380.0).abs() < 0.05 * 380.0, "{row}");
        if out.is_none() && (v - 380.0).abs() > WATCHDOG_BAND * 380.0 {
            out = Some(t);
        }
        if takeover.is_none() && cells[6] == "vsc" {
            takeover = Some(t);
        }
    }
    // DER 2 takes over once the bus has left the band, within T^wd of leaving it.
    let (out, t) = (
        out.expect("the bus leaves the band"),
        takeover.expect("a takeover"),
    );
    assert!(
        t >= out && t - out <= WATCHDOG_TIME + 1e-9,
        "left the band at {out} s, took over at {t} s"
    );
    let modes = &summary.final_state.der_mode;
    assert_eq!(modes.get("1").map(String::as_str), Some("off"));
    assert_eq!(modes.get("2").map(String::as_str), Some("vsc"));
    assert_eq!(modes.get("3").map(String::as_str), Some("vsc"));
    let v = *summary.final_state.bus_voltage.get("bus").unwrap();
    assert!(
        (v - 380.0).abs() < 0.02 * 380.0,
        "droop holds the bus: {v} V"
    );
}

/// The meshed example (24 DERs on a six-bus ring with a chord, 2 ms symbols): every DER
/// decodes the same view in every period, and the bus stays within ±5 % of v_ref. With a
/// settling of four symbols (8 ms) before the request slot after the main round, the PI's
/// slow answer to the last claim moved the slot's two windows apart by about θ, a few DERs
/// sensed a request the others did not and ran a recovery round alone: period 3 disagreed
/// (docs/powertalk.md, "Quiet before sensing").
#[test]
fn the_meshed_example_agrees_in_every_period() {
    let text = include_str!("../../../examples/meshed.toml");
    let s = Scenario::from_toml_str(text, "examples/meshed.toml").unwrap();
    assert!(s.grid.buses.len() >= 6 && s.ders.len() >= 24);
    let (summary, _) = simulate_every(&s, s.run.duration);
    assert_eq!(summary.periods.len(), 3);
    for p in &summary.periods {
        assert_eq!(p.agreed, Some(true), "period {}: {:?}", p.index, p.missing);
        let [lo, hi] = p.v_band;
        assert!(lo > 361.0 && hi < 399.0, "period {}: {lo}..{hi} V", p.index);
    }
}
