//! `sdmg` without a subcommand: the main job on the embedded case study.

mod common;
use common::*;

#[test]
fn main_job_prints_the_case_study_end_to_end() {
    let tmp = tempfile::tempdir().unwrap();
    let r: Run = std::process::Command::new(env!("CARGO_BIN_EXE_sdmg"))
        .current_dir(tmp.path())
        .output()
        .expect("sdmg runs")
        .into();
    assert_eq!(r.code, 0, "{}", r.stderr);
    // It ends by writing the attack experiment and the report into ./sdmg-out.
    let out = tmp.path().join("sdmg-out");
    for file in [
        "report.html",
        "attack/result.json",
        "attack/table.csv",
        "attack/dynamic-jam/currents.png",
        "attack/static-jam/voltage.svg",
    ] {
        assert!(out.join(file).is_file(), "{file} missing");
    }
    assert!(r.stdout.contains("sdmg-out/report.html"), "{}", r.stdout);
    assert_contains_all(
        &r.stdout,
        &[
            "subgraphs {1, 2, 4, 5, 7} {3, 6, 8} {9}",
            "VSC set V = {1, 2, 4, 5}",
            // The channel the simulation runs (resilient), then the paper's for comparison.
            "The power-talk channel of the simulation (resilient protocol, the default):",
            "T^PTCh  = 4.5117 s",
            "The paper protocol's, for comparison",
            "T^PTCh  = 4.1454 s",
            "static V = {1, 2, 4, 5}",
            "DVSSS over power talk",
        ],
    );
    // Table III: one row per tertiary period; the static set cannot share under the jammer,
    // the sets DVSSS chooses leave DER 2 out and share.
    let rows: Vec<&str> = r
        .stdout
        .lines()
        .skip_while(|l| !l.contains("DVSSS V"))
        .skip(1)
        .take_while(|l| l.trim_start().starts_with(char::is_numeric))
        .collect();
    assert_eq!(rows.len(), 3, "{}", r.stdout);
    for row in rows {
        let (static_part, dynamic_part) = row.split_once("}").unwrap();
        assert!(static_part.contains("{1, 2, 4, 5"), "{row}");
        let cells: Vec<&str> = dynamic_part.split_whitespace().collect();
        // Not sharing: J^sc of at least 0.1 A, the campaign's threshold (0.97, 1.89 and
        // 0.18 A; 0.97, 1.09 and 0.90 A before the secondary control stopped winding up
        // against a converter on its current limit).
        let static_j_sc: f64 = cells[1].parse().unwrap();
        assert!(static_j_sc >= 0.1, "{row}");
        let (set, rest) = dynamic_part
            .split_once('{')
            .unwrap()
            .1
            .split_once('}')
            .unwrap();
        assert!(!set.split(", ").any(|id| id == "2"), "{row}");
        let dynamic_j_sc: f64 = rest.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!(dynamic_j_sc < 0.1, "{row}");
        assert!(row.trim_end().ends_with("yes"), "{row}");
    }
}
