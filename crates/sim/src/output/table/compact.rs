//! A set of DER ids as people read it in a terminal or a report: runs of ids as ranges and,
//! past [`SET_WIDTH`], a count with the first ids. The files keep every id ([`super::id_set`]).

/// The widest a set is printed for people [characters]: two of them and a period's figures
/// (Table III's rows) fit a line of under 100 characters.
pub const SET_WIDTH: usize = 20;

/// `{1–4, 7, 9–12}`: runs of three or more consecutive ids as ranges (en dash), pairs and
/// single ids as they are; past [`SET_WIDTH`] characters, the count and as many of the first
/// pieces as fit, without braces since it is not the whole set: `48 DERs: 1–20, 23, …` (at
/// least the first piece). `{}` when empty; ids in any order, each counted once.
pub fn compact_set(ids: &[u32]) -> String {
    let mut ids = ids.to_vec();
    ids.sort_unstable();
    ids.dedup();
    let pieces = pieces(&ids);
    let whole = format!("{{{}}}", pieces.join(", "));
    if whole.chars().count() <= SET_WIDTH {
        return whole;
    }
    const MORE: &str = ", …";
    let mut out = format!("{} DERs: {}", ids.len(), pieces[0]);
    for p in &pieces[1..] {
        if out.chars().count() + 2 + p.chars().count() + MORE.chars().count() > SET_WIDTH {
            break;
        }
        out.push_str(", ");
        out.push_str(p);
    }
    out.push_str(MORE);
    out
}

/// The ascending, distinct `ids` as ranges (`9–12`) and single ids.
fn pieces(ids: &[u32]) -> Vec<String> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < ids.len() {
        let mut j = i;
        while j + 1 < ids.len() && ids[j + 1] == ids[j] + 1 {
            j += 1;
        }
        if j - i >= 2 {
            out.push(format!("{}–{}", ids[i], ids[j]));
        } else {
            out.extend(ids[i..=j].iter().map(u32::to_string));
        }
        i = j + 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn runs_become_ranges_pairs_and_singles_stay() {
        assert_eq!(compact_set(&[]), "{}");
        assert_eq!(compact_set(&[5]), "{5}");
        assert_eq!(compact_set(&[1, 2, 4]), "{1, 2, 4}");
        assert_eq!(
            compact_set(&[1, 2, 3, 4, 7, 9, 10, 11, 12]),
            "{1–4, 7, 9–12}"
        );
        assert_eq!(compact_set(&[12, 9, 10, 11, 11]), "{9–12}");
        let all: Vec<u32> = (1..=255).collect();
        assert_eq!(compact_set(&all), "{1–255}");
        // At the width, whole; one character more, abbreviated.
        assert_eq!(compact_set(&[1, 3, 5, 7, 9, 110]), "{1, 3, 5, 7, 9, 110}");
        assert_eq!(compact_set(&[1, 3, 5, 7, 9, 1100]), "6 DERs: 1, 3, 5, …");
    }

    #[test]
    fn past_the_width_a_count_and_the_first_ids() {
        let mut ids: Vec<u32> = (1..=20).collect();
        ids.extend([23, 25, 27]);
        ids.extend(30..=53);
        assert_eq!(ids.len(), 47);
        assert_eq!(compact_set(&ids), "47 DERs: 1–20, 23, …");
        // Every other id of 255: the count and the ids that fit.
        let odd: Vec<u32> = (1..=255).step_by(2).collect();
        assert_eq!(compact_set(&odd), "128 DERs: 1, 3, 5, …");
        for set in [&ids, &odd] {
            assert!(compact_set(set).chars().count() <= SET_WIDTH);
        }
        // A first piece wider than the rest of the line is still shown.
        let wide = [1_000_000_000, 1_000_000_001, 1_000_000_002, 3_000_000_000];
        assert_eq!(compact_set(&wide), "4 DERs: 1000000000–1000000002, …");
    }
}
