//! Plain-text tables for terminal output: right-aligned columns under a header.

/// A table of string cells; column widths adapt to the content.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    pub fn new<S: Into<String>>(header: impl IntoIterator<Item = S>) -> Self {
        Table {
            header: header.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    pub fn row<S: Into<String>>(&mut self, cells: impl IntoIterator<Item = S>) {
        self.rows.push(cells.into_iter().map(Into::into).collect());
    }

    /// Renders with two leading spaces and two spaces between columns.
    pub fn render(&self) -> String {
        let columns = self.header.len();
        let mut width: Vec<usize> = self.header.iter().map(|h| h.chars().count()).collect();
        for row in &self.rows {
            for (w, cell) in width.iter_mut().zip(row) {
                *w = (*w).max(cell.chars().count());
            }
        }
        let line = |cells: &[String]| {
            let mut s = String::from(" ");
            for (i, w) in width.iter().enumerate().take(columns) {
                let cell = cells.get(i).map(String::as_str).unwrap_or("");
                let pad = w - cell.chars().count();
                s.push(' ');
                s.push_str(&" ".repeat(pad));
                s.push_str(cell);
                s.push(' ');
            }
            s.truncate(s.trim_end().len());
            s.push('\n');
            s
        };
        let mut out = line(&self.header);
        for row in &self.rows {
            out.push_str(&line(row));
        }
        out
    }
}

/// `{1–4, 7}` for a set of DER ids, `48 DERs: 1–20, 23, …` past a width: every set the
/// CLI prints for people (tables, plots' labels, the report).
pub use sdmg_sim::table::compact_set;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aligns_columns_to_the_widest_cell() {
        let mut t = Table::new(["a", "long header"]);
        t.row(["12345", "x"]);
        assert_eq!(t.render(), "      a  long header\n  12345            x\n");
    }

    #[test]
    fn formats_id_sets() {
        assert_eq!(compact_set(&[1, 2, 4]), "{1, 2, 4}");
        assert_eq!(compact_set(&[1, 2, 3, 4, 7]), "{1–4, 7}");
        assert_eq!(compact_set(&[]), "{}");
    }
}
