//! `sdmg fmu`: what it refuses, and that it never leaves a broken file. (The FMU it writes is
//! loaded and run by FMPy in crates/fmu/tests/python.)

mod common;

use common::{Run, assert_input_error, scenario_in_temp_dir, sdmg, write};
use sdmg_sim::scenario::CASE_STUDY;
use std::fs;
use std::path::Path;

/// `sdmg fmu --out OUT --library LIBRARY`: the case study (no scenario given) packaged with
/// the binary `library`.
fn fmu_of_the_case_study(out: &Path, library: &Path) -> Run {
    sdmg(&[
        "fmu",
        "--out",
        &out.display().to_string(),
        "--library",
        &library.display().to_string(),
    ])
}

#[test]
fn a_bad_scenario_is_an_input_error_and_writes_nothing() {
    let (tmp, bad) = scenario_in_temp_dir(
        "bad.toml",
        &CASE_STUDY.replace("primary_period = 1e-4", "primary_period = -1e-4"),
    );
    let out = tmp.path().join("x.fmu");
    let r = sdmg(&[
        "fmu",
        &bad.display().to_string(),
        "--out",
        &out.display().to_string(),
    ]);
    assert_input_error(&r, &["bad.toml", "primary_period"]);
    assert!(!out.exists());
}

#[test]
fn a_missing_binary_is_named_and_an_existing_fmu_is_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("grid.fmu");
    fs::write(&out, b"an earlier FMU").unwrap();
    let missing = tmp.path().join("nowhere/libsdmg_fmu.so");
    let r = fmu_of_the_case_study(&out, &missing);
    assert_eq!(r.code, 1, "stderr: {}", r.stderr);
    assert!(r.stderr.contains("nowhere/libsdmg_fmu.so"), "{}", r.stderr);
    assert_eq!(fs::read(&out).unwrap(), b"an earlier FMU");
    // No temporary file is left beside it.
    assert_eq!(fs::read_dir(tmp.path()).unwrap().count(), 1);
}

#[test]
fn the_fmu_holds_its_description_binary_and_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    // Any file stands for the binary: the packaging copies it as it is.
    let library = write(tmp.path(), "lib.so", "not really a library");
    let out = tmp.path().join("case.fmu");
    let r = fmu_of_the_case_study(&out, &library);
    assert_eq!(r.code, 0, "stderr: {}", r.stderr);
    assert!(
        r.stdout.contains("9 DERs, step T^pc = 0.0001 s"),
        "{}",
        r.stdout
    );
    let bytes = fs::read(&out).unwrap();
    // A zip archive whose entries are named in its central directory.
    assert_eq!(&bytes[..4], b"PK\x03\x04");
    let text = String::from_utf8_lossy(&bytes);
    let binary = format!(
        "binaries/{}/sdmg_cyber{}",
        sdmg_fmu::platform().unwrap(),
        std::env::consts::DLL_SUFFIX
    );
    for entry in ["modelDescription.xml", &binary, "resources/scenario.toml"] {
        assert!(text.contains(entry), "no {entry}");
    }
}
