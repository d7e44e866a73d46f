//! `sdmg` without a subcommand: the main job on the embedded case study.

mod common;
use common::*;

#[test]
fn main_job_prints_the_case_study_end_to_end() {
    let r = sdmg(&[]);
    assert_eq!(r.code, 0, "{}", r.stderr);
    for needle in [
        "subgraphs {1, 2, 4, 5, 7} {3, 6, 8} {9}",
        "VSC set V = {1, 2, 4, 5}",
        "T^PTCh  = 4.1454 s",
        "static V = {1, 2, 4, 5}",
    ] {
        assert!(
            r.stdout.contains(needle),
            "{needle:?} missing from\n{}",
            r.stdout
        );
    }
    // One table row per tertiary period, each with a J^sc above the sharing tolerance.
    let rows: Vec<&str> = r
        .stdout
        .lines()
        .skip_while(|l| !l.contains("J^sc [A]"))
        .skip(1)
        .take_while(|l| l.trim_start().starts_with(char::is_numeric))
        .collect();
    assert_eq!(rows.len(), 3, "{}", r.stdout);
    for row in rows {
        let j_sc: f64 = row.split_whitespace().last().unwrap().parse().unwrap();
        assert!(j_sc > 0.5, "{row}");
    }
}
