//! Cross-check against ngspice: the same 5-bus network (R-L lines, two of them with L = 0,
//! bus capacitors, a capacitor-free junction, resistive loads, constant current sources for
//! the converter terminals) is written as a SPICE netlist, simulated with `ngspice -b`, and
//! compared with `dc_operating_point` and `Transient` (a) in steady state and (b) through a
//! load step at t = 10 ms.
//!
//! Skipped (with a message, not failed) when `ngspice` is not on PATH:
//! `apt-get install ngspice`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use sdmg_grid::{Network, NetworkBuilder, TerminalModel, Transient, dc_operating_point};

/// Bus capacitances [F] (bus 2 is a resistive junction).
const CAPS: [f64; 5] = [2.2e-3, 1.0e-3, 0.0, 1.5e-3, 0.8e-3];
/// Lines (from, to, R [Ω], L [H]); lines 1 and 4 are purely resistive.
const LINES: [(usize, usize, f64, f64); 6] = [
    (0, 1, 0.05, 60e-6),
    (1, 2, 0.08, 0.0),
    (2, 3, 0.04, 40e-6),
    (3, 4, 0.10, 100e-6),
    (4, 0, 0.07, 0.0),
    (1, 3, 0.09, 80e-6),
];
/// Loads (bus, R [Ω]) always connected.
const LOADS: [(usize, f64); 4] = [(1, 20.0), (2, 15.0), (3, 25.0), (4, 30.0)];
/// The load switched in at `T_STEP` (bus, R [Ω]).
const STEP_LOAD: (usize, f64) = (4, 12.0);
/// Converter terminals (bus, constant current [A]).
const TERMINALS: [(usize, f64); 3] = [(0, 60.0), (1, 25.0), (3, 30.0)];
/// Load step time [s], end of the transient [s], Transient step [s].
const T_STEP: f64 = 10e-3;
const T_END: f64 = 40e-3;
const H: f64 = 1e-5;

fn network() -> Network {
    let mut nb = NetworkBuilder::new();
    for c in CAPS {
        nb.add_bus(c);
    }
    for (f, t, r, l) in LINES {
        nb.add_line(f, t, r, l);
    }
    for (b, r) in LOADS {
        nb.add_load(b, r);
    }
    // The switched load starts open.
    nb.add_load(STEP_LOAD.0, f64::INFINITY);
    for (b, _) in TERMINALS {
        nb.add_terminal(b);
    }
    nb.build().unwrap()
}

/// The vectors written by ngspice, in order: bus voltages, then inductive line currents.
fn vector_names() -> Vec<String> {
    let mut names: Vec<String> = (0..CAPS.len()).map(|b| format!("v(n{b})")).collect();
    for (l, &(_, _, _, ind)) in LINES.iter().enumerate() {
        if ind > 0.0 {
            names.push(format!("i(l{l})"));
        }
    }
    names
}

fn netlist(dir: &Path) -> String {
    let mut s = String::from("* sdmg-grid cross-check network\n");
    for (j, (b, i)) in TERMINALS.iter().enumerate() {
        // A SPICE current source pushes its current from n+ through itself to n-.
        writeln!(s, "I{j} 0 n{b} DC {i:e}").unwrap();
    }
    for (b, c) in CAPS.iter().enumerate() {
        if *c > 0.0 {
            writeln!(s, "C{b} n{b} 0 {c:e}").unwrap();
        }
    }
    for (l, (f, t, r, ind)) in LINES.iter().enumerate() {
        if *ind > 0.0 {
            writeln!(s, "R{l} n{f} m{l} {r:e}").unwrap();
            writeln!(s, "L{l} m{l} n{t} {ind:e}").unwrap();
        } else {
            writeln!(s, "R{l} n{f} n{t} {r:e}").unwrap();
        }
    }
    for (k, (b, r)) in LOADS.iter().enumerate() {
        writeln!(s, "RLOAD{k} n{b} 0 {r:e}").unwrap();
    }
    // The load step: a conductance scaled by a control voltage ramping 0 → 1 within 0.1 µs
    // centred on T_STEP (the PWL corners are breakpoints for ngspice's step control).
    let (b, r) = STEP_LOAD;
    writeln!(
        s,
        "VCTL ctl 0 PWL(0 0 {:e} 0 {:e} 1)",
        T_STEP - 0.05e-6,
        T_STEP + 0.05e-6
    )
    .unwrap();
    writeln!(s, "BSTEP n{b} 0 I = V(n{b}) * V(ctl) / {r:e}").unwrap();
    s.push_str(".options reltol=1e-7 abstol=1e-12 vntol=1e-9 chgtol=1e-16 method=trap\n");
    s.push_str(".control\nset wr_singlescale\nset wr_vecnames\noption numdgt=15\n");
    let vecs = vector_names().join(" ");
    writeln!(s, "op\nwrdata {} {vecs}", dir.join("op.txt").display()).unwrap();
    // Print step 10 µs, no output delay, maximum internal step 0.5 µs.
    writeln!(
        s,
        "tran 10u {T_END:e} 0 0.5u\nwrdata {} {vecs}",
        dir.join("tran.txt").display()
    )
    .unwrap();
    s.push_str("quit\n.endc\n.end\n");
    s
}

/// A table written by `wrdata`: the scale (time) and one column per requested vector.
struct Table {
    scale: Vec<f64>,
    columns: Vec<Vec<f64>>,
}

/// Parses `wrdata` output robustly: with or without the header of vector names
/// (`wr_vecnames`), with one scale column (`wr_singlescale`) or a scale before each vector;
/// non-numeric lines other than the header are rejected.
fn parse_wrdata(text: &str, names: &[String]) -> Result<Table, String> {
    let mut header: Option<Vec<String>> = None;
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        if tokens.is_empty() {
            continue;
        }
        let parsed: Result<Vec<f64>, _> = tokens.iter().map(|t| t.parse::<f64>()).collect();
        match parsed {
            Ok(row) => rows.push(row),
            Err(_) if header.is_none() && rows.is_empty() => {
                header = Some(tokens.iter().map(|t| t.to_ascii_lowercase()).collect());
            }
            Err(e) => return Err(format!("line {}: {e}: {line:?}", n + 1)),
        }
    }
    if rows.is_empty() {
        return Err("no data rows".into());
    }
    let width = rows[0].len();
    if let Some((n, _)) = rows.iter().enumerate().find(|(_, r)| r.len() != width) {
        return Err(format!("data row {n} has a different number of columns"));
    }
    // Column index of each vector.
    let index: Vec<usize> = match &header {
        Some(h) if h.len() == width => names
            .iter()
            .map(|name| {
                let alt = name
                    .strip_prefix("i(")
                    .and_then(|s| s.strip_suffix(')'))
                    .map(|dev| format!("{dev}#branch"));
                h.iter()
                    .enumerate()
                    .skip(1)
                    .find(|(_, c)| **c == *name || Some(c.as_str()) == alt.as_deref())
                    .map(|(i, _)| i)
                    .ok_or_else(|| format!("vector {name} not in header {h:?}"))
            })
            .collect::<Result<_, _>>()?,
        _ if width == names.len() + 1 => (1..=names.len()).collect(),
        _ if width == 2 * names.len() => (0..names.len()).map(|i| 2 * i + 1).collect(),
        _ => return Err(format!("{width} columns for {} vectors", names.len())),
    };
    Ok(Table {
        scale: rows.iter().map(|r| r[0]).collect(),
        columns: index
            .iter()
            .map(|&c| rows.iter().map(|r| r[c]).collect())
            .collect(),
    })
}

impl Table {
    /// Column `c` linearly interpolated at time `t`.
    fn at(&self, c: usize, t: f64) -> f64 {
        let s = &self.scale;
        let k = s.partition_point(|&x| x <= t).clamp(1, s.len() - 1);
        let (t0, t1) = (s[k - 1], s[k]);
        let (y0, y1) = (self.columns[c][k - 1], self.columns[c][k]);
        if t1 == t0 {
            return y1;
        }
        y0 + (y1 - y0) * (t - t0) / (t1 - t0)
    }
}

struct TempDir(PathBuf);

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn ngspice_available() -> bool {
    Command::new("ngspice")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success())
}

#[test]
fn matches_ngspice() {
    if !ngspice_available() {
        println!(
            "SKIPPED: ngspice is not on PATH; install it to run this cross-check \
             (Debian/Ubuntu: apt-get install ngspice)"
        );
        return;
    }
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let dir = TempDir(
        std::env::temp_dir().join(format!("sdmg-grid-ngspice-{}-{nanos}", std::process::id())),
    );
    std::fs::create_dir_all(&dir.0).unwrap();
    let cir = dir.0.join("network.cir");
    std::fs::write(&cir, netlist(&dir.0)).unwrap();
    let out = Command::new("ngspice")
        .arg("-b")
        .arg(&cir)
        .current_dir(&dir.0)
        .output()
        .expect("run ngspice");
    let log = format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "ngspice failed:\n{log}");
    let names = vector_names();
    let read = |file: &str| {
        let text = std::fs::read_to_string(dir.0.join(file))
            .unwrap_or_else(|e| panic!("{file}: {e}\nngspice output:\n{log}"));
        parse_wrdata(&text, &names).unwrap_or_else(|e| panic!("{file}: {e}"))
    };
    let op = read("op.txt");
    let tran = read("tran.txt");

    let net = network();
    let n_bus = CAPS.len();
    let inductive: Vec<usize> = (0..LINES.len()).filter(|&l| LINES[l].3 > 0.0).collect();
    let u: Vec<f64> = TERMINALS.iter().map(|&(_, i)| i).collect();
    let models: Vec<TerminalModel> = u.iter().map(|&i| TerminalModel::Current(i)).collect();
    let mut loads: Vec<f64> = LOADS.iter().map(|&(_, r)| r).collect();
    loads.push(f64::INFINITY);

    // (a) Steady state: ngspice's operating point vs dc_operating_point and vs the transient
    // after 1 s.
    let dc = dc_operating_point(&net, &models, &loads).unwrap();
    let mut worst_dc: f64 = 0.0;
    for b in 0..n_bus {
        let spice = op.columns[b][0];
        worst_dc = worst_dc.max((dc.bus_voltages[b] - spice).abs() / spice.abs());
    }
    for (c, &l) in inductive.iter().enumerate() {
        let spice = op.columns[n_bus + c][0];
        worst_dc = worst_dc.max((dc.line_currents[l] - spice).abs() / spice.abs().max(1.0));
    }
    let mut sim = Transient::new(&net, 1e-4).unwrap();
    for _ in 0..10_000 {
        sim.step(&u).unwrap();
    }
    let mut worst_ss: f64 = 0.0;
    for b in 0..n_bus {
        let spice = op.columns[b][0];
        worst_ss = worst_ss.max((sim.bus_voltages()[b] - spice).abs() / spice.abs());
    }
    println!(
        "ngspice operating point: max relative deviation {worst_dc:.2e} (dc_operating_point), \
         {worst_ss:.2e} (Transient after 1 s)"
    );
    // ngspice solves the same linear system to ~1e-12; reltol etc. do not apply to `op` of a
    // linear circuit. 1e-9 leaves room for its printing and gmin.
    assert!(worst_dc < 1e-9, "DC: {worst_dc}");
    assert!(worst_ss < 1e-9, "transient steady state: {worst_ss}");

    // (b) Load step at T_STEP, from the operating point, at h and 2h (to see which side's
    // error dominates).
    let run = |h: f64| {
        let mut sim = Transient::new(&net, h).unwrap();
        sim.set_state_from_dc(&dc).unwrap();
        let steps = (T_END / h).round() as u64;
        let step_at = (T_STEP / h).round() as u64;
        let (mut max_dv, mut max_di, mut max_dv_rel, mut swing): (f64, f64, f64, f64) =
            (0.0, 0.0, 0.0, 0.0);
        for k in 1..=steps {
            if k == step_at + 1 {
                sim.set_load_resistance(LOADS.len(), STEP_LOAD.1).unwrap();
            }
            sim.step(&u).unwrap();
            let t = sim.time();
            for b in 0..n_bus {
                let spice = tran.at(b, t);
                let d = (sim.bus_voltages()[b] - spice).abs();
                max_dv = max_dv.max(d);
                max_dv_rel = max_dv_rel.max(d / spice.abs());
                swing = swing.max((spice - dc.bus_voltages[b]).abs());
            }
            for (c, &l) in inductive.iter().enumerate() {
                let spice = tran.at(n_bus + c, t);
                max_di = max_di.max((sim.line_currents()[l] - spice).abs());
            }
        }
        println!(
            "ngspice load-step transient ({} ngspice points, h = {h:e} s): max |Δv| = \
             {max_dv:.3e} V (relative {max_dv_rel:.2e}; the step moves the voltages by up to \
             {swing:.1} V), max |Δi| on inductive lines = {max_di:.3e} A",
            tran.scale.len()
        );
        (max_dv, max_dv_rel, max_di, swing)
    };
    let v_scale = dc.bus_voltages.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let i_scale = inductive
        .iter()
        .fold(0.0f64, |m, &l| m.max(dc.line_currents[l].abs()));
    let (dv_2h, _, _, _) = run(2.0 * H);
    let (max_dv, max_dv_rel, max_di, swing) = run(H);
    // Tolerance: the trapezoidal phase error of the fastest line mode (ω ≈ 5e3 rad/s,
    // ωh = 0.05, damped within ~2 ms, α ≈ 500 1/s) is ~(ω/α)(ωh)²/12 ≈ 2e-3 rad on a swing of
    // up to ~150 V: < 0.3 V, i.e. < 1e-3 of 380 V, as a worst case; ngspice runs with reltol 1e-7
    // and 0.5 µs steps, far more accurate. We assert 1e-3 relative on voltages and 1e-3 of
    // the current scale on line currents (the brief's tolerance), and, as evidence that the
    // remaining difference is our O(h²) error and not a modelling difference, that it shrinks
    // about fourfold from 2h to h.
    assert!(
        max_dv_rel < 1e-3,
        "bus voltages deviate by {max_dv_rel:.2e} relative"
    );
    assert!(max_dv < 1e-3 * v_scale);
    assert!(
        max_di < 1e-3 * i_scale.max(1.0),
        "line currents deviate by {max_di} A"
    );
    let ratio = dv_2h / max_dv;
    assert!(
        (3.0..5.0).contains(&ratio),
        "error ratio 2h/h = {ratio}, expected ≈ 4"
    );
    // And the step did something measurable.
    assert!(
        swing > 1.0,
        "the load step moved the voltages by only {swing} V"
    );
}

#[test]
fn wrdata_parser_handles_layouts() {
    let names = vec!["v(n0)".to_string(), "i(l1)".to_string()];
    let with_header = " time v(n0) i(L1) \n 0.0 1.0 2.0\n 1.0 3.0 4.0\n";
    let t = parse_wrdata(with_header, &names).unwrap();
    assert_eq!(t.columns[1], vec![2.0, 4.0]);
    assert!((t.at(0, 0.5) - 2.0).abs() < 1e-15);
    let branch_header = "time l1#branch v(n0)\n0 5 6\n";
    let t = parse_wrdata(branch_header, &names).unwrap();
    assert_eq!((t.columns[0][0], t.columns[1][0]), (6.0, 5.0));
    let no_header = "0 1 2\n1 3 4\n";
    assert_eq!(
        parse_wrdata(no_header, &names).unwrap().columns[0],
        vec![1.0, 3.0]
    );
    let pairs = "0 1 0 2\n1 3 1 4\n";
    assert_eq!(
        parse_wrdata(pairs, &names).unwrap().columns[1],
        vec![2.0, 4.0]
    );
    assert!(parse_wrdata("time v(n0) i(l1)\n0 nan? 1\n", &names).is_err());
    assert!(parse_wrdata("", &names).is_err());
}
