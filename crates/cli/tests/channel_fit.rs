//! Each command checks what it uses: `sdmg select` and `sdmg ptch --scenario` answer on any
//! valid layout, and a power-talk channel that does not fit the tertiary period is a warning
//! for `select`, an input error (exit 2, file, line, key) wherever DVSSS is simulated.

mod common;
use common::layouts::family;
use common::*;
use std::path::Path;

/// `sdmg ptch --scenario FILE --json`: (U, whether the worst case fits, its length [s]).
fn channel(path: &Path) -> (u64, bool, f64) {
    let v = json(&sdmg(&[
        "ptch",
        "--scenario",
        &path.display().to_string(),
        "--json",
    ]));
    let r = &v["resilient"];
    (
        r["ders"].as_u64().unwrap(),
        r["fit"]["fits"].as_bool().unwrap(),
        r["fit"]["needed"].as_f64().unwrap(),
    )
}

/// The lines of `stderr` that are warnings.
fn warnings(stderr: &str) -> Vec<&str> {
    stderr
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect()
}

#[test]
fn select_and_ptch_answer_on_every_layout_and_select_warns_of_a_misfit() {
    let dir = tempfile::tempdir().unwrap();
    let (mut fit, mut misfit) = (0, 0);
    for (i, text) in family().iter().enumerate() {
        let path = write(dir.path(), &format!("layout-{i}.toml"), text);
        let file = path.display().to_string();
        let (ders, fits, needed) = channel(&path);
        let ptch = sdmg(&["ptch", "--scenario", &file]);
        assert_eq!(ptch.code, 0, "{file}: {}", ptch.stderr);
        assert_eq!(
            ptch.stdout.contains("does NOT fit"),
            !fits,
            "{}",
            ptch.stdout
        );

        let select = sdmg(&["select", &file]);
        assert_eq!(select.code, 0, "{file}: {}", select.stderr);
        assert!(select.stdout.contains("VSC set V = "), "{}", select.stdout);
        let warned = warnings(&select.stderr);
        if fits {
            fit += 1;
            assert!(warned.is_empty(), "{file}: {}", select.stderr);
        } else {
            misfit += 1;
            // Where the channel's length comes from with default periods: the last [[der]].
            let ders_at = text.lines().enumerate().filter(|(_, l)| *l == "[[der]]");
            let line = 1 + ders_at.last().unwrap().0;
            let want = format!(
                "warning: {file}:{line}: control.tertiary_period: the resilient power-talk \
                 channel of {ders} DERs lasts {needed:.3} s ("
            );
            assert_eq!(warned.len(), 1, "{}", select.stderr);
            assert!(warned[0].starts_with(&want), "{}\nwant {want}", warned[0]);
        }
    }
    // The family holds both kinds (3–13 DERs: from 11 on, the default 10 s is too short).
    assert!(fit >= 5 && misfit >= 5, "{fit} fit, {misfit} do not");
}

#[test]
fn every_command_that_simulates_dvsss_refuses_a_misfit_with_the_warning_of_select() {
    let dir = tempfile::tempdir().unwrap();
    let texts = family();
    let (path, text) = texts
        .iter()
        .enumerate()
        .map(|(i, t)| (write(dir.path(), &format!("layout-{i}.toml"), t), t))
        .find(|(p, _)| !channel(p).1)
        .expect("the family has a misfit");
    let file = path.display().to_string();
    let select = sdmg(&["select", &file]);
    let warning = warnings(&select.stderr)[0]
        .strip_prefix(&format!("warning: {file}:"))
        .unwrap()
        .to_owned();
    let (line, rest) = warning.split_once(": ").unwrap();
    // The error is the warning's message at its line, column 1 ([[der]]), with the quote.
    let want = format!("sdmg: error: {file}:{line}:1: {rest}\n{line:>4} | [[der]]\n");
    let out = |name: &str| dir.path().join(name).display().to_string();
    for args in [
        vec!["simulate", &file, "--out", &out("simulate")],
        vec!["fmu", &file, "--out", &out("x.fmu")],
        vec![
            "experiment",
            "attack",
            "--scenario",
            &file,
            "--out",
            &out("attack"),
        ],
        vec![
            "experiment",
            "campaign",
            "--scenario",
            &file,
            "--runs",
            "2",
            "--out",
            &out("c"),
        ],
        vec![
            "experiment",
            "security",
            "--scenario",
            &file,
            "--runs",
            "1",
            "--out",
            &out("s"),
        ],
    ] {
        let run = sdmg(&args);
        assert_eq!(run.code, 2, "{args:?}: {}", run.stderr);
        assert!(
            run.stderr.starts_with(&want),
            "{args:?}:\n{}\nwant\n{want}",
            run.stderr
        );
    }
    // The selection-only experiments run no channel.
    let with_generation = format!("{text}\n[generation]\nmin = 1000\nmax = 4000\n");
    let drawn = write(dir.path(), "drawn.toml", &with_generation);
    let topologies = sdmg(&[
        "experiment",
        "topologies",
        "--scenario",
        &drawn.display().to_string(),
        "--graphs",
        "2",
        "--realizations",
        "5",
        "--out",
        &out("topologies"),
    ]);
    assert_eq!(topologies.code, 0, "{}", topologies.stderr);
}
