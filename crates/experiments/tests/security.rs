//! Tests of the security matrix: the draws, the cells' scenarios, a small matrix simulated end
//! to end, and that neither threads nor shards change it.

mod common;
use common::{SHORT, merged, run_in_pool, shard_texts};
use rand::{Rng, RngCore};
use sdmg_experiments::security::matrix::{ATTACKS, CELLS, DEFENCES, START};
use sdmg_experiments::security::{Cell, RunRecord, SecurityMatrix};
use sdmg_experiments::shard;
use sdmg_experiments::{Experiment, Header, Kind, run};
use sdmg_sim::rng::{Purpose, stream};
use sdmg_sim::scenario::{CASE_STUDY, EventKind};

fn matrix(text: &str, seed: u64, runs: u64) -> SecurityMatrix {
    SecurityMatrix::new(
        Header::new(Kind::Security, text.into(), seed, runs, None),
        "c.toml",
    )
    .unwrap()
}

#[test]
fn draws_follow_their_documented_definition() {
    let m = matrix(CASE_STUDY, 5, 4);
    for r in 0..4 {
        let mut rng = stream(5, Purpose::Security, r);
        let seed = rng.next_u64() >> 1;
        let target = [1, 2, 4, 5][rng.random_range(0..4usize)];
        let start = rng.random_range(START.0 * 20.0..=START.1 * 20.0);
        let d = m.draw(r);
        assert_eq!((d.run, d.seed, d.target, d.start), (r, seed, target, start));
        assert!((20.0..=30.0).contains(&d.start));
    }
    assert_ne!(m.draw(0).seed, m.draw(1).seed);
}

#[test]
fn indices_and_cells_correspond() {
    let m = matrix(CASE_STUDY, 1, 3);
    assert_eq!(m.len(), CELLS * 3);
    assert_eq!(CELLS, 32);
    for i in 0..m.len() {
        let c = m.cell(i);
        assert!(c.attack < ATTACKS.len() && c.defence < DEFENCES.len() && c.run < 3);
        assert_eq!(m.index(c), i);
    }
    assert_eq!(
        m.cell(3 * 4 + 2),
        Cell {
            attack: 1,
            defence: 0,
            run: 2
        }
    );
}

/// A cell's scenario: the scenario's own jammer gone, its load steps kept, the row's attack
/// added at the drawn start, the column's `[security]` keys and the run's seed.
#[test]
fn a_cell_is_the_scenario_with_its_attack_and_defence() {
    let m = matrix(CASE_STUDY, 1, 2);
    let loads = |s: &sdmg_sim::scenario::Scenario| {
        s.events
            .iter()
            .filter(|e| matches!(e.kind, EventKind::Load { .. }))
            .count()
    };
    let attacks = |s: &sdmg_sim::scenario::Scenario| -> Vec<&'static str> {
        s.events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Attack(a) => Some(a.kind()),
                _ => None,
            })
            .collect()
    };
    for (a, kinds) in [
        (0, vec![]),
        (1, vec!["jam"]),
        (2, vec!["forge"]),
        (3, vec!["forge"]),
        (4, vec!["replay"]),
        (5, vec!["insider"]),
    ] {
        for (d, column) in DEFENCES.iter().enumerate() {
            let s = m
                .scenario_of(Cell {
                    attack: a,
                    defence: d,
                    run: 1,
                })
                .unwrap();
            assert_eq!(loads(&s), 3, "the case study's load steps");
            assert_eq!(attacks(&s), kinds, "{}", ATTACKS[a].name);
            assert_eq!(s.seed, m.draw(1).seed);
            assert_eq!(s.security.authentication, column.authentication);
            assert_eq!(s.security.trim, column.trim);
            assert_eq!(s.security.plausibility, column.plausibility);
        }
    }
    let forge = m.events(2, 1);
    let d = m.draw(1);
    assert_eq!(
        forge,
        format!(
            "[[event]]\nat = {}\nkind = \"forge\"\nder = {}\nv_bias = 25.0\n",
            ryu::Buffer::new().format(d.start),
            d.target
        )
    );
}

#[test]
fn scenarios_the_matrix_cannot_use_are_refused() {
    let no_static = CASE_STUDY.replace("static = [1, 2, 4, 5]", "");
    let e = SecurityMatrix::new(Header::new(Kind::Security, no_static, 1, 2, None), "c.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no static set") && e.contains("security"), "{e}");
    let short = CASE_STUDY.replace("duration = 60.0", "duration = 20.0");
    let e = SecurityMatrix::new(Header::new(Kind::Security, short, 1, 2, None), "c.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("c.toml: run.duration must be a positive whole number")
            && e.contains("at least 2"),
        "{e}"
    );
}

/// Two runs of every cell on the case study: forged +25 V gossip without a defence moves the
/// bus more than 2 % of v_ref at the run's end; with authentication every forged datagram is
/// refused and the bus ends within 0.1 V of the attack-free, undefended run; the insider is
/// flagged by the plausibility check; nothing is flagged without an attack when the check is
/// off.
#[test]
fn the_matrix_on_the_case_study() {
    let m = matrix(CASE_STUDY, 1, 2);
    let out = run(&m, &|_| {}).unwrap();
    let r = &out.result;
    assert_eq!(r.cells.len(), 32);
    let cell = |a: &str, d: &str| r.cell(a, d).unwrap();
    let end = |a: &str, d: &str, run: u64| {
        let i = m.index(Cell {
            attack: ATTACKS.iter().position(|x| x.name == a).unwrap(),
            defence: DEFENCES.iter().position(|x| x.name == d).unwrap(),
            run,
        });
        out.runs[i as usize].figures.end_deviation.unwrap()
    };
    let forged = cell("forge-v", "none");
    assert_eq!(forged.aim.unwrap().count, 2, "{forged:?}");
    assert!(forged.end_deviation.unwrap().mean > 0.02 * 380.0);
    assert!(forged.rejected.injected > 1000 && forged.rejected.total() == 0);
    let auth = cell("forge-v", "auth");
    assert_eq!(auth.aim.unwrap().count, 0, "{auth:?}");
    assert_eq!(auth.rejected.bad_tag, auth.rejected.injected);
    for run in 0..2 {
        let (a, free) = (end("forge-v", "auth", run), end("none", "none", run));
        assert!((a - free).abs() < 0.1, "run {run}: {a} against {free} V");
    }
    let replay = cell("replay", "auth");
    assert_eq!(replay.rejected.replayed, replay.rejected.injected);
    assert_eq!(replay.aim.unwrap().count, 0, "{replay:?}");
    let insider = cell("insider-v", "auth+resilient");
    assert_eq!(insider.target_flagged, Some(2), "{insider:?}");
    for d in ["none", "auth"] {
        let free = cell("none", d);
        assert_eq!(free.flagged_runs, 0);
        assert_eq!(free.rejected, Default::default());
        assert_eq!(
            (free.voltage_moved.count, free.sharing_broken.count),
            (0, 0)
        );
        assert!(free.aim.is_none() && free.target_flagged.is_none());
    }
    // The aim is the figure of the row's kind.
    assert_eq!(forged.aim, Some(forged.voltage_moved));
    let current = cell("forge-i", "none");
    assert_eq!(current.aim, Some(current.sharing_broken));
    let fa = &r.false_alarms;
    assert_eq!(fa.len(), 4);
    assert_eq!(fa[0].runs.count, 0);
    // The result reads back from its JSON.
    let text = serde_json::to_string(r).unwrap();
    let back: sdmg_experiments::security::result::SecurityResult =
        serde_json::from_str(&text).unwrap();
    assert_eq!(&back, r);
}

#[test]
fn threads_and_shards_change_nothing() {
    let m = matrix(SHORT, 3, 2);
    let one = run_in_pool(1, &m);
    assert_eq!(run_in_pool(2, &m), one, "1 and 2 threads");
    let mut texts = shard_texts(&m, 3);
    texts.reverse();
    assert_eq!(shard::total(m.header()), m.len());
    assert_eq!(merged(&m, &texts).unwrap(), one);
}

/// A record edited in a shard is refused, naming what is wrong.
#[test]
fn edited_records_are_refused() {
    let m = matrix(CASE_STUDY, 3, 1);
    let good = RunRecord {
        index: 5,
        attack: "jam".into(),
        defence: "auth".into(),
        run: 0,
        figures: sdmg_experiments::security::measure::CellRun {
            periods: vec![sdmg_experiments::security::measure::PeriodFigures {
                index: 0,
                vsc: vec![1, 2],
                j_sc: Some(0.1),
                v_band: [379.0, 381.0],
                flagged: vec![1],
            }],
            end_deviation: Some(0.5),
            rejected: Default::default(),
            error: None,
        },
    };
    assert_eq!(m.check(&good), Ok(()));
    let mut bad = good.clone();
    bad.attack = "replay".into();
    assert!(
        m.check(&bad)
            .unwrap_err()
            .contains("index 5 is attack `jam`")
    );
    let mut bad = good.clone();
    bad.figures.periods[0].flagged = vec![42];
    assert!(m.check(&bad).unwrap_err().contains("DER 42"));
    let mut bad = good.clone();
    bad.figures.periods[0].vsc = vec![2, 1];
    assert!(m.check(&bad).unwrap_err().contains("strictly ascending"));
    let mut bad = good.clone();
    bad.figures.periods[0].v_band = [f64::NAN, 1.0];
    assert!(m.check(&bad).is_err());
    let mut bad = good;
    bad.figures.end_deviation = Some(-1.0);
    assert!(m.check(&bad).is_err());
}
