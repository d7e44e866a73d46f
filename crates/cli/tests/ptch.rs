//! `sdmg ptch` against the paper and against an independent computation.

mod common;
use common::*;

/// The keys of a JSON object, sorted.
fn keys(v: &serde_json::Value) -> Vec<&str> {
    let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    keys.sort_unstable();
    keys
}

const PAPER_KEYS: [&str; 6] = [
    "backoff_window",
    "p_c",
    "t_contention",
    "t_contention_free",
    "t_dt",
    "t_ptch",
];

#[test]
fn defaults_reproduce_the_paper() {
    let v = json(&sdmg(&["ptch", "--json", "--protocol=paper"]));
    assert_eq!(keys(&v), PAPER_KEYS);
    assert_eq!(v["backoff_window"], 165);
    let close = |k: &str, x: f64| {
        let got = v[k].as_f64().unwrap();
        assert!((got - x).abs() < 1e-9, "{k}: {got} vs {x}");
    };
    close("t_dt", 0.0828);
    close("t_contention", 1.2402);
    close("t_contention_free", 2.9052);
    close("t_ptch", 4.1454);
    assert!(v["p_c"].as_f64().unwrap() > 0.8);
    // The default protocol is the resilient one: the paper's keys and values stay, and its
    // channel comes in `resilient`.
    let r = json(&sdmg(&["ptch", "--json"]));
    let mut with_resilient = PAPER_KEYS.to_vec();
    with_resilient.insert(2, "resilient");
    assert_eq!(keys(&r), with_resilient);
    for k in PAPER_KEYS {
        assert_eq!(r[k], v[k], "{k}");
    }
}

/// The definition of eq. (pc) computed the slow way: scan B upwards, p_c as B!/(B−U)!/B^U
/// through a running ratio of factorials.
fn reference(
    u: u64,
    e: u64,
    target: f64,
    slot: f64,
    bits: u64,
    symbol: f64,
    guard: f64,
) -> [f64; 5] {
    let mut b = u;
    let p_c = loop {
        let mut ratio = 1.0f64;
        for k in 0..u {
            ratio *= (b - k) as f64 / b as f64;
        }
        if ratio > target {
            break ratio;
        }
        b += 1;
    };
    let t_dt = bits as f64 * symbol + guard;
    let t_c = u as f64 * t_dt + b as f64 * slot;
    let t_cf = bits as f64 * symbol * e as f64 + u as f64 * guard;
    [b as f64, p_c, t_dt, t_c, t_cf]
}

#[test]
fn other_parameter_sets_agree_with_an_independent_computation() {
    let cases: [(u64, u64, f64, f64, u64, f64, f64); 5] = [
        (4, 6, 0.9, 0.002, 16, 0.005, 0.001),
        (12, 20, 0.5, 0.004, 8, 0.02, 0.003),
        (2, 1, 0.99, 0.001, 4, 0.01, 0.0),
        (30, 100, 0.8, 0.003, 12, 0.01, 0.0028),
        (1, 0, 0.7, 0.003, 8, 0.01, 0.0028),
    ];
    for (u, e, target, slot, bits, symbol, guard) in cases {
        let args = [
            "ptch".to_string(),
            "--json".into(),
            format!("--ders={u}"),
            format!("--edges={e}"),
            format!("--target-pc={target}"),
            format!("--slot={slot}"),
            format!("--bits={bits}"),
            format!("--symbol={symbol}"),
            format!("--guard={guard}"),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let v = json(&sdmg(&args));
        let [b, p_c, t_dt, t_c, t_cf] = reference(u, e, target, slot, bits, symbol, guard);
        assert_eq!(v["backoff_window"].as_f64().unwrap(), b, "U={u}");
        for (key, want) in [
            ("p_c", p_c),
            ("t_dt", t_dt),
            ("t_contention", t_c),
            ("t_contention_free", t_cf),
            ("t_ptch", t_c + t_cf),
        ] {
            let got = v[key].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-12 * want.abs().max(1.0),
                "U={u} {key}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn scenario_gives_u_and_e() {
    let dir = tempfile::tempdir().unwrap();
    let example = sdmg(&["example"]);
    assert_eq!(example.code, 0);
    let path = write(dir.path(), "case.toml", &example.stdout);
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--scenario",
        path.to_str().unwrap(),
    ]));
    // Nine DERs, nine wireless links in the case study.
    let [b, _, _, t_c, t_cf] = reference(9, 9, 0.8, 0.003, 8, 0.01, 0.0028);
    assert_eq!(v["backoff_window"].as_f64().unwrap(), b);
    assert!((v["t_contention"].as_f64().unwrap() - t_c).abs() < 1e-12);
    assert!((v["t_contention_free"].as_f64().unwrap() - t_cf).abs() < 1e-12);
    // A flag overrides the scenario.
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--edges=36",
        "--scenario",
        path.to_str().unwrap(),
    ]));
    assert!((v["t_ptch"].as_f64().unwrap() - 4.1454).abs() < 1e-9);
}

#[test]
fn readable_output_names_the_quantities() {
    let paper = sdmg(&["ptch", "--protocol", "paper"]);
    let default = sdmg(&["ptch"]);
    for r in [&paper, &default] {
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert_contains_all(
            &r.stdout,
            &[
                "B       = 165",
                "T^c     = 1.2402 s",
                "T^cf    = 2.9052 s",
                "T^PTCh  = 4.1454 s",
            ],
        );
    }
    // The paper protocol shows sdmg's frames for it; the default, the resilient channel.
    assert!(
        paper.stdout.contains("With sdmg's frames"),
        "{}",
        paper.stdout
    );
    assert!(!paper.stdout.contains("Resilient"), "{}", paper.stdout);
    assert!(
        default.stdout.contains("Resilient power-talk channel"),
        "{}",
        default.stdout
    );
    assert!(!default.stdout.contains("With sdmg's frames"));
}

#[test]
fn bad_parameters_are_input_errors() {
    assert_input_error(&sdmg(&["ptch", "--target-pc=1.5"]), &["target_pc"]);
    assert_input_error(&sdmg(&["ptch", "--ders=0"]), &["U"]);
    assert_input_error(&sdmg(&["ptch", "--slot=-1"]), &["slot"]);
    assert_input_error(&sdmg(&["ptch", "--slot=abc"]), &["--slot"]);
    assert_input_error(
        &sdmg(&["ptch", "--scenario", "/nonexistent/dir/missing.toml"]),
        &["missing.toml"],
    );
}

/// `ptch --json --guard 1e308` printed `null` durations; a guard not shorter than the symbol
/// and durations that overflow are refused, naming the flag, for either protocol.
#[test]
fn physically_meaningless_durations_are_refused() {
    for protocol in ["resilient", "paper"] {
        for guard in ["1e308", "0.01"] {
            let r = sdmg(&["ptch", "--json", "--protocol", protocol, "--guard", guard]);
            assert_input_error(
                &r,
                &[
                    "--guard: guard (τ) = ",
                    "is not shorter than the symbol (T^pt) = 0.01 s",
                ],
            );
            assert!(r.stdout.is_empty(), "{}", r.stdout);
        }
        for (flag, value) in [("--symbol", "1e308"), ("--slot", "1e308")] {
            let r = sdmg(&["ptch", "--json", "--protocol", protocol, flag, value]);
            assert_input_error(&r, &["is not a finite number of seconds"]);
        }
    }
    // Every duration printed is a number.
    let v = json(&sdmg(&[
        "ptch", "--json", "--symbol", "1e300", "--guard", "1e299",
    ]));
    let text = v.to_string();
    assert!(!text.contains("null"), "{text}");
}

// ---------------------------------------------------------------------------------------
// The resilient protocol, against the formulas of the layout module doc
// (sdmg_agent::powertalk::resilient::layout), computed here independently.

/// Q(x) = ∫_x^∞ φ(t) dt by Simpson's rule over [x, x + 12] (the rest is below 1e-30).
fn q(x: f64) -> f64 {
    let n = 20_000;
    let h = 12.0 / n as f64;
    let phi = |t: f64| (-0.5 * t * t).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut sum = phi(x) + phi(x + 12.0);
    for i in 1..n {
        sum += phi(x + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    sum * h / 3.0
}

/// The resilient channel's inputs.
#[derive(Clone, Copy)]
struct Res {
    u: usize,
    target: f64,
    slot: f64,
    symbol: f64,
    amplitude: f64,
    guard: f64,
    tpc: f64,
    sigma: f64,
    rounds: usize,
    window: u64,
    tertiary: f64,
    discovery: f64,
}

const CASE: Res = Res {
    u: 9,
    target: 0.8,
    slot: 0.003,
    symbol: 0.01,
    amplitude: 0.5,
    guard: 0.0028,
    tpc: 1e-4,
    sigma: 0.01,
    rounds: 3,
    window: 20,
    tertiary: 20.0,
    discovery: 10.0,
};

/// K, claims a recovery round has room for (sdmg_sim::scenario::powertalk::RECOVERY_FRAMES).
const K: usize = 2;

/// Checks `sdmg ptch --json`'s `resilient` object against the module doc's formulas.
fn check_resilient(v: &serde_json::Value, p: Res) {
    let r = &v["resilient"];
    let close = |got: &serde_json::Value, want: f64, what: &str| {
        let got = got
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: {got:?} in {r}"));
        // 1e-14 absolute: p_main and p_miss are differences of probabilities near 1.
        assert!(
            (got - want).abs() <= 1e-9 * want.abs() + 1e-14,
            "U={} {what}: {got} vs {want}",
            p.u
        );
    };
    let u = p.u as f64;
    let sources = p.u.min(16) as f64;
    let weakest = p.amplitude / (1.25 * sources);
    let theta = weakest / 2.0;
    // n: the smallest count ≥ 2 whose differential noise σ·√(2/n) is at most θ/6.
    let n = (2..)
        .find(|&n| p.sigma * (2.0 / n as f64).sqrt() * 6.0 <= theta)
        .unwrap();
    let window_time = n as f64 * p.tpc;
    let slot = p.slot.max(p.guard + window_time);
    let settle = 4.0 * p.symbol;
    // T^w: sensed slots wait for the primary loop's slow answer, at least 40 ms.
    let quiet_time = settle.max(0.04);
    let claim_slot = 22.0 * p.symbol + settle + p.guard;
    let t_c = u * claim_slot + (quiet_time - settle);
    let t_dt = 30.0 * p.symbol + quiet_time + p.guard + window_time;
    let t_r = K as f64 * t_dt + p.window as f64 * slot;
    let t_q = 2.0 * p.guard + window_time + quiet_time;
    // The link field: a bit per other slot, or beyond 40 slots a count and six indices.
    let link_field = |m: usize| {
        let bitmap = m - 1;
        let list = 3 + 6 * (usize::BITS - (m - 2).leading_zeros()) as usize;
        bitmap.min(list)
    };
    let t_a = |m: usize| {
        m as f64 * ((10 + link_field(m)) as f64 * p.symbol + settle + p.guard)
            + (quiet_time - settle)
    };
    let t_rep = (u + 1.0) * t_q + t_dt;
    let t_cut = (u + 1.0) * t_q;
    let quiet = t_c + t_q + t_a(p.u) + t_q + t_q;
    let worst = t_c + p.rounds as f64 * (t_q + t_r) + t_a(p.u) + t_rep + t_cut;
    let needed = 0.1f64.max(p.guard) + 2.0 * p.symbol + worst + 2.0 * p.tpc;
    let budget = p.tertiary - p.discovery;
    let p_sense = if p.sigma == 0.0 {
        0.0
    } else {
        q(theta / (p.sigma * (2.0 / n as f64).sqrt()))
    };
    let slots = p.rounds as f64 * (p.window as f64 + 1.0) + 2.0 * (u + 1.0);
    let sense = u * slots * p_sense;
    // The frame model is the layout's (checked by sdmg-agent's tests); the rest follows from
    // it: a miss in the main round, and two claims or more missed.
    let p_frame = r["p_frame"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&p_frame), "{p_frame}");
    let q_ok = 1.0 - p_frame;
    let p_main = 1.0 - q_ok.powf(u * u);
    let two = 1.0 - q_ok.powf(u * u) - u * (1.0 - q_ok.powf(u)) * q_ok.powf(u * (u - 1.0));

    assert_eq!(r["ders"], p.u);
    assert_eq!(r["sources"], p.u.min(16));
    assert_eq!(r["sense_samples"], n);
    assert_eq!(r["rounds"], p.rounds);
    assert_eq!(r["recovery_window"], p.window);
    assert_eq!(r["recovery_frames"], K);
    assert_eq!(
        (&r["slot_claim_symbols"], &r["claim_symbols"]),
        (&22.into(), &30.into())
    );
    for (key, want) in [
        ("weakest", weakest),
        ("threshold", theta),
        ("slot", slot),
        ("claim_slot", claim_slot),
        ("quiet", quiet_time),
        ("t_main", t_c),
        ("t_dt", t_dt),
        ("t_round", t_r),
        ("t_request", t_q),
        ("t_repair", t_rep),
        ("t_report", t_cut),
        ("t_channel_quiet", quiet),
        ("t_channel", worst),
        ("sense_slots", slots),
        ("p_miss_sense", sense),
        ("p_main", p_main),
        ("p_miss", (two.max(0.0) + sense).min(1.0)),
    ] {
        close(&r[key], want, key);
    }
    if p_sense > 0.0 {
        // Simpson's Q against the library's: 1e-7 relative is plenty for a 1e-9 rate.
        let got = r["p_sense"].as_f64().unwrap();
        assert!(
            (got - p_sense).abs() <= 1e-7 * p_sense,
            "{got} vs {p_sense}"
        );
    } else {
        assert_eq!(r["p_sense"], 0.0);
    }
    let rounds = r["recovery"].as_array().unwrap();
    assert_eq!(rounds.len(), p.rounds);
    for (i, round) in rounds.iter().enumerate() {
        assert_eq!(round["round"], i + 1);
        assert_eq!(round["window"], p.window);
        assert_eq!(round["claims"], K);
        close(
            &round["end"],
            t_c + (i + 1) as f64 * (t_q + t_r),
            "round end",
        );
        close(
            &round["start"],
            t_c + i as f64 * (t_q + t_r) + t_q,
            "round start",
        );
    }
    let ann = r["announcements"].as_array().unwrap();
    // One slot per commissioned DER.
    assert_eq!(ann.len(), 1);
    for (a, m) in ann.iter().zip([p.u]) {
        assert_eq!(a["intervals"], m);
        assert_eq!(a["symbols"], 10 + link_field(m));
        close(&a["t_announce"], t_a(m), "T^a(M)");
    }
    let f = &r["fit"];
    close(&f["budget"], budget, "budget");
    close(&f["needed"], needed, "needed");
    close(&f["spare"], budget - needed, "spare");
    assert_eq!(f["fits"], needed <= budget, "{f}");
    let cap = &r["capacity"];
    assert_eq!(cap["bits"], 12);
    assert_eq!(cap["paper_bits"], 10);
    assert_eq!(cap["extra_symbols"], 2);
    close(&cap["min_watts"], 1.0, "min");
    close(&cap["max_watts"], 1e6, "max");
    close(&cap["paper_max_watts"], 10_230.0, "paper max");
    close(&cap["t_extra"], u * 2.0 * p.symbol, "extra symbols");
}

#[test]
fn case_study_resilient_channel_agrees_with_the_layout_formulas() {
    let v = json(&sdmg(&["ptch", "--json"]));
    check_resilient(&v, CASE);
    let r = &v["resilient"];
    // The numbers of the layout's own test, as a check of the reference above.
    assert_eq!(r["sense_samples"], 15);
    assert!((r["t_main"].as_f64().unwrap() - 2.3652).abs() < 1e-9);
    assert!((r["t_channel_quiet"].as_f64().unwrap() - 4.5117).abs() < 1e-9);
    // The case study's channel misses a DER less than once in a thousand channels, and
    // fits in T^tc − T^d = 10 s with 1.7580 s to spare.
    let p_miss = r["p_miss"].as_f64().unwrap();
    assert!(p_miss < 1e-3 && p_miss > 1e-8, "{p_miss}");
    assert_eq!(r["fit"]["fits"], true);
    assert!((r["fit"]["spare"].as_f64().unwrap() - 1.7580).abs() < 1e-9);
}

#[test]
fn case_study_readable_output_shows_the_resilient_numbers() {
    let r = sdmg(&["ptch"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_contains_all(
        &r.stdout,
        &[
            "U = 9 commissioned DERs",
            "θ       = 0.0222 V",
            "n       = 15 samples",
            "σ_s'    = 0.0043 s",
            "T^dt'   = 0.3443 s",
            "T^cl    = 0.2628 s",
            "T^c     = 2.3652 s   (U·T^cl + T^w − T^s, no contention)",
            "T^w     = 0.0400 s   (max(T^s, 40 ms)",
            "recovery round 1      T^q + T^r = 0.0471 + 0.7746 s   (B_r = 20, K = 2 claims), \
         ends by 3.1869 s",
            "recovery round 3",
            "T^a(9)  = 2.0052 s",
            "T^rep(9) = 0.8153 s",
            "T^rp(9) = 0.4710 s",
            "T^PTCh  = 4.5117 s",
            "T^PTCh  = 8.1218 s",
            "8.2420 s of 10.0000 s (20 s − 10 s): fits, 1.7580 s to spare",
            "p_miss  = 4.329e-7",
            "12 bits, log scale 1 W – 1 MW within ±0.169 %",
            "U·2·T^pt = 0.1800 s",
        ],
    );
    assert!(!r.stdout.contains("recovery round 4"));
}

#[test]
fn other_resilient_parameter_sets_agree_with_the_layout_formulas() {
    let cases = [
        Res {
            u: 6,
            target: 0.9,
            slot: 0.002,
            symbol: 0.005,
            guard: 0.001,
            tpc: 2e-4,
            sigma: 0.03,
            rounds: 2,
            window: 12,
            tertiary: 30.0,
            discovery: 5.0,
            ..CASE
        },
        Res {
            u: 4,
            sigma: 0.0,
            rounds: 0,
            window: 5,
            ..CASE
        },
        Res {
            u: 12,
            target: 0.5,
            tpc: 5e-5,
            rounds: 8,
            window: 40,
            tertiary: 12.0,
            discovery: 2.0,
            ..CASE
        },
    ];
    for p in cases {
        let args = [
            "ptch".to_string(),
            "--json".into(),
            format!("--ders={}", p.u),
            format!("--target-pc={}", p.target),
            format!("--slot={}", p.slot),
            format!("--symbol={}", p.symbol),
            format!("--guard={}", p.guard),
            format!("--sample-period={}", p.tpc),
            format!("--noise={}", p.sigma),
            format!("--recovery-rounds={}", p.rounds),
            format!("--recovery-window={}", p.window),
            format!("--tertiary-period={}", p.tertiary),
            format!("--discovery={}", p.discovery),
        ];
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        check_resilient(&json(&sdmg(&args)), p);
    }
}

#[test]
fn sixteen_ders_do_not_fit_in_a_20_s_period() {
    let p = Res { u: 16, ..CASE };
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--ders=16",
        "--tertiary-period=20",
    ]));
    check_resilient(&v, p);
    let fit = &v["resilient"]["fit"];
    assert_eq!(fit["fits"], false);
    let spare = fit["spare"].as_f64().unwrap();
    assert!(spare < -3.0, "{spare}");
    let r = sdmg(&["ptch", "--ders=16", "--tertiary-period=20"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    let verdict = format!("does NOT fit, {:.4} s too long", -spare);
    assert!(r.stdout.contains(&verdict), "{verdict:?} in\n{}", r.stdout);
    assert!(r.stdout.contains("a longer --tertiary-period"));
    // A longer period fits the same channel.
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--ders=16",
        "--tertiary-period=40",
    ]));
    check_resilient(
        &v,
        Res {
            tertiary: 40.0,
            ..p
        },
    );
    assert_eq!(v["resilient"]["fit"]["fits"], true);
}

/// The case study with seven more DERs (one of them offline), the paper protocol so that the
/// scenario loads although its resilient channel would not fit, and other sampling, noise and
/// discovery.
fn sixteen_der_scenario() -> String {
    let mut text = sdmg(&["example"]).stdout;
    assert!(text.contains("noise = 0.01 "));
    text = text.replace(
        "noise = 0.01 ",
        "noise = 0.02\nprotocol = \"paper\"\n# noise = 0.01 ",
    );
    text = text.replace("discovery = 10.0 ", "discovery = 8.0 ");
    text = text.replace("primary_period = 1e-4 ", "primary_period = 2e-4 ");
    for id in 10..=16 {
        let online = if id == 16 { "online = false\n" } else { "" };
        text += &format!(
            "\n[[der]]\nid = {id}\nposition = [{x}.0, 900.0]\ncapacity = 2000.0\n{online}",
            x = 100 * id
        );
    }
    text
}

#[test]
fn the_resilient_channel_counts_every_commissioned_der_of_a_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "sixteen.toml", &sixteen_der_scenario());
    let path = path.to_str().unwrap();
    // The scenario's protocol is the paper's: its six keys only.
    let v = json(&sdmg(&["ptch", "--json", "--scenario", path]));
    assert_eq!(keys(&v), PAPER_KEYS);
    // The paper protocol counts the 15 online DERs, the resilient one all 16.
    let [b15, ..] = reference(15, 0, 0.8, 0.003, 8, 0.01, 0.0028);
    assert_eq!(v["backoff_window"].as_f64().unwrap(), b15);
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--protocol=resilient",
        "--scenario",
        path,
    ]));
    assert_eq!(v["backoff_window"].as_f64().unwrap(), b15);
    let p = Res {
        u: 16,
        tpc: 2e-4,
        sigma: 0.02,
        discovery: 8.0,
        ..CASE
    };
    check_resilient(&v, p);
    assert_eq!(v["resilient"]["fit"]["fits"], false);
    // Flags override the scenario.
    let v = json(&sdmg(&[
        "ptch",
        "--json",
        "--protocol=resilient",
        "--noise=0.005",
        "--tertiary-period=60",
        "--scenario",
        path,
    ]));
    check_resilient(
        &v,
        Res {
            sigma: 0.005,
            tertiary: 60.0,
            ..p
        },
    );
    assert_eq!(v["resilient"]["fit"]["fits"], true);
    // The resilient flags do not apply to the scenario's paper protocol.
    assert_input_error(
        &sdmg(&["ptch", "--noise=0.02", "--scenario", path]),
        &["--noise", "protocol = \"paper\"", "--protocol resilient"],
    );
}

#[test]
fn bad_resilient_flags_are_input_errors() {
    for (args, needles) in [
        (
            &["--protocol=foo"][..],
            &["--protocol", "resilient", "paper"][..],
        ),
        (&["--recovery-rounds=9"], &["--recovery-rounds", "0..=8"]),
        (&["--recovery-rounds=-1"], &["--recovery-rounds"]),
        (
            &["--recovery-window=1"],
            &["--recovery-window", "2..=10000"],
        ),
        (&["--noise=-0.01"], &["--noise", ">= 0"]),
        (&["--noise=nan"], &["--noise"]),
        (&["--noise=abc"], &["--noise"]),
        (&["--sample-period=0"], &["--sample-period", "> 0"]),
        (&["--sample-period=inf"], &["--sample-period"]),
        (&["--tertiary-period=-20"], &["--tertiary-period", "> 0"]),
        (&["--discovery=0"], &["--discovery", "> 0"]),
        (
            &["--discovery=20"],
            &["--discovery", "--tertiary-period", "T^tc = 20 s"],
        ),
        (
            &["--tertiary-period=5"],
            &["--discovery", "T^d = 10 s", "T^tc = 5 s"],
        ),
        (&["--ders=256"], &["--ders", "255"]),
        (&["--ders=0"], &["U"]),
        // Refused before the search for B, which would take minutes.
        (
            &["--ders=4294967296"],
            &["U = 4294967296", "at most 256 DERs"],
        ),
        (
            &["--protocol=paper", "--recovery-rounds=2", "--discovery=3"],
            &["--recovery-rounds, --discovery", "--protocol paper"],
        ),
    ] {
        let mut all = vec!["ptch"];
        all.extend_from_slice(args);
        assert_input_error(&sdmg(&all), needles);
    }
    // The same values are fine where they apply.
    for args in [
        &["--recovery-rounds=0"][..],
        &["--recovery-rounds=8", "--tertiary-period=40"],
        &["--recovery-window=2"],
        &["--noise=0"],
        &["--ders=1"],
        &["--protocol=paper", "--ders=20"],
    ] {
        let mut all = vec!["ptch", "--json"];
        all.extend_from_slice(args);
        let r = sdmg(&all);
        assert_eq!(r.code, 0, "{args:?}: {}", r.stderr);
    }
}

/// `--tag-bits b`: a b-symbol tag on every claim costs b·T^pt on each of the worst case's
/// U + R·K + 1 = 16 claims. At the case study one symbol leaves 1.598 s of the 1.758 s to
/// spare; 16 symbols (2.56 s) and 32 (5.12 s) do not fit T^tc − T^d = 10 s, and fit from
/// T^tc = 20.802 s and 23.362 s.
#[test]
fn a_claim_tag_costs_b_symbols_per_claim() {
    let plain = json(&sdmg(&["ptch", "--json"]));
    assert!(plain["resilient"].get("tag").is_none());
    for (bits, extra, fits, spare, min_ttc) in [
        (1, 0.16, true, 1.598, 20.0 - 1.598),
        (16, 2.56, false, -0.802, 20.802),
        (32, 5.12, false, -3.362, 23.362),
    ] {
        let v = json(&sdmg(&["ptch", "--json", &format!("--tag-bits={bits}")]));
        let t = &v["resilient"]["tag"];
        let close = |k: &str, x: f64| {
            let got = t[k].as_f64().unwrap();
            assert!((got - x).abs() < 1e-9, "b = {bits}, {k}: {got} vs {x}");
        };
        assert_eq!(t["bits"], bits);
        assert_eq!(t["claims"], 16);
        close("t_frame", bits as f64 * 0.01);
        close("t_dt", 0.3443 + bits as f64 * 0.01);
        close("t_extra", extra);
        close("t_channel", 8.1218 + extra);
        close("spare", spare);
        close("min_tertiary_period", min_ttc);
        assert_eq!(t["fits"], fits, "b = {bits}");
        // The untagged channel's figures stay as they were.
        assert_eq!(v["resilient"]["t_channel"], plain["resilient"]["t_channel"]);
    }
    let r = sdmg(&["ptch", "--tag-bits", "16"]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    assert_contains_all(
        &r.stdout,
        &[
            "b = 16 symbols on every claim: +0.1600 s each",
            "T^dt' = 0.5043 s",
            "10.6818 s at worst (+2.5600 s: 16 claims of the worst case)",
            "10.8020 s of 10.0000 s: does NOT fit, 0.8020 s too long (it fits from T^tc = 20.8020 s)",
        ],
    );
    let r = sdmg(&["ptch", "--tag-bits", "16", "--tertiary-period", "23"]);
    assert!(
        r.stdout
            .contains("10.8020 s of 13.0000 s: fits, 2.1980 s to spare"),
        "{}",
        r.stdout
    );
    for (args, needle) in [
        (&["ptch", "--tag-bits", "0"][..], "--tag-bits"),
        (
            &["ptch", "--tag-bits", "16", "--protocol", "paper"],
            "--tag-bits",
        ),
    ] {
        let r = sdmg(args);
        assert_eq!(r.code, 2, "{args:?}: {}", r.stderr);
        assert!(r.stderr.contains(needle), "{args:?}: {}", r.stderr);
    }
}
