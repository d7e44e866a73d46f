//! `sdmg ptch` against the paper and against an independent computation.

mod common;
use common::*;

#[test]
fn defaults_reproduce_the_paper() {
    let v = json(&sdmg(&["ptch", "--json"]));
    let obj = v.as_object().unwrap();
    let mut keys: Vec<&str> = obj.keys().map(String::as_str).collect();
    keys.sort_unstable();
    assert_eq!(
        keys,
        [
            "backoff_window",
            "p_c",
            "t_contention",
            "t_contention_free",
            "t_dt",
            "t_ptch"
        ]
    );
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
    let r = sdmg(&["ptch"]);
    assert_eq!(r.code, 0);
    for needle in [
        "B       = 165",
        "T^c     = 1.2402 s",
        "T^cf    = 2.9052 s",
        "T^PTCh  = 4.1454 s",
    ] {
        assert!(
            r.stdout.contains(needle),
            "{needle:?} missing from\n{}",
            r.stdout
        );
    }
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
