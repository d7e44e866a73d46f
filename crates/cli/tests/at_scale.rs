//! Output that reads at 64 and 255 DERs: the sets in the tables people read are compact
//! (ranges, past a width a count and the first ids), the files keep every id.

mod common;
use common::*;

/// `ders` DERs 1 m apart on one bus, the static policy over `static_set`, 0.1 s tertiary
/// periods for 0.3 s: three short periods.
fn static_grid(ders: u32, static_set: &[u32]) -> String {
    let mut text = String::from("name = \"at scale\"\n\n");
    for id in 1..=ders {
        text.push_str(&format!(
            "[[der]]\nid = {id}\nposition = [{id}, 0]\ncapacity = 1000\n\n"
        ));
    }
    let set: Vec<String> = static_set.iter().map(u32::to_string).collect();
    text.push_str(&format!(
        "[[load]]\npower = {}\n\n[selection]\npolicy = \"static\"\nstatic = [{}]\n\n\
         [control]\ntertiary_period = 0.1\n\n[run]\nduration = 0.3\n",
        500 * ders,
        set.join(", ")
    ));
    text
}

/// Runs `sdmg simulate` on `static_grid(ders, set)`: its period table's V column and the
/// static set as summary.json lists it.
fn simulate_static(ders: u32, set: &[u32]) -> (Vec<String>, Vec<u64>) {
    let (dir, path) = scenario_in_temp_dir("scale.toml", &static_grid(ders, set));
    let out = dir.path().join("out");
    let run = simulate(&path, &out, &["--record-every", "0.1"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let table: Vec<&str> = run
        .stdout
        .lines()
        .filter(|l| !l.starts_with("wrote"))
        .collect();
    assert_eq!(
        table.len(),
        4,
        "a header and three periods:\n{}",
        run.stdout
    );
    for line in &table {
        assert!(line.chars().count() < 100, "{} chars: {line}", line.len());
    }
    // The V column: right-aligned under its header, after "start [s]".
    let end = table[0].find(" V ").unwrap() + 2;
    let begin = table[0].find("start [s]").unwrap() + "start [s]".len();
    let v = table[1..]
        .iter()
        .map(|l| {
            l.chars()
                .take(end)
                .skip(begin)
                .collect::<String>()
                .trim()
                .to_owned()
        })
        .collect();
    let summary = read_json(&out.join("summary.json"));
    let listed = summary["periods"][0]["vsc"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    (v, listed)
}

#[test]
fn the_period_table_stays_narrow_at_64_and_255_ders() {
    // 64 DERs: 1–40 but 23 and 31, and 50–64.
    let set: Vec<u32> = (1..=40)
        .filter(|i| ![23, 31].contains(i))
        .chain(50..=64)
        .collect();
    let (v, listed) = simulate_static(64, &set);
    assert_eq!(v, vec!["53 DERs: 1–22, …"; 3]);
    assert_eq!(
        listed,
        set.iter().map(|&i| u64::from(i)).collect::<Vec<_>>()
    );
    // 255 DERs: every id but the multiples of 3.
    let set: Vec<u32> = (1..=255).filter(|i| i % 3 != 0).collect();
    let (v, listed) = simulate_static(255, &set);
    assert_eq!(v, vec!["170 DERs: 1, 2, 4, …"; 3]);
    assert_eq!(listed.len(), 170);
    // A run of ids is one range, whatever its length.
    let all: Vec<u32> = (1..=255).collect();
    assert_eq!(simulate_static(255, &all).0, vec!["{1–255}"; 3]);
}

#[test]
fn select_prints_compact_sets_at_64_ders() {
    let set: Vec<u32> = (1..=64).collect();
    let (_dir, path) = scenario_in_temp_dir("scale.toml", &static_grid(64, &set));
    let run = sdmg(&["select", &path.display().to_string()]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(run.stdout.contains("subgraphs {1–64}\n"), "{}", run.stdout);
    let v = run
        .stdout
        .lines()
        .find(|l| l.starts_with("VSC set V = "))
        .expect("the selected set");
    assert!(v.chars().count() < 100, "{v}");
}
