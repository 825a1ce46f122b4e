//! The lab's reference files: space-separated text, one row per 10 ms control tick, no header.
//!
//! `ref_cart_*.txt` rows are poses `x z θ ψ` (m, rad); `ref_qinde_*.txt` rows are actuator lengths
//! `q13 q23 q33 q42` (m). Both are written with 6 decimals.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// The lab controller's tick: one row every 10 ms (100 Hz).
pub const LAB_TICK_S: f64 = 0.01;

/// Parse rows of exactly four finite numbers; `source` names the file in error messages.
pub fn parse_rows(text: &str, source: &str) -> Result<Vec<[f64; 4]>> {
    parse_table::<4>(text, source)
}

/// Parse rows of exactly `N` finite numbers; `source` names the file in error messages.
pub(crate) fn parse_table<const N: usize>(text: &str, source: &str) -> Result<Vec<[f64; N]>> {
    let mut rows = Vec::new();
    for (index, line) in text.lines().enumerate() {
        let line_no = index + 1;
        let trimmed = line.trim();
        if trimmed.is_empty() {
            continue;
        }
        // A byte-order mark at the start of the file is not part of the first number.
        let trimmed = if index == 0 {
            trimmed.trim_start_matches('\u{feff}')
        } else {
            trimmed
        };
        let fields: Vec<&str> = trimmed.split_whitespace().collect();
        if fields.len() != N {
            return Err(Error::input(format!(
                "{source}:{line_no}: expected {N} space-separated numbers, found {} field(s)",
                fields.len()
            )));
        }
        let mut row = [0.0; N];
        for (col, field) in fields.iter().enumerate() {
            let value: f64 = field.parse().map_err(|_| {
                Error::input(format!(
                    "{source}:{line_no}: column {}: {} is not a number",
                    col + 1,
                    crate::error::quoted(field)
                ))
            })?;
            if !value.is_finite() {
                return Err(Error::input(format!(
                    "{source}:{line_no}: column {}: '{field}' is not a finite number",
                    col + 1
                )));
            }
            row[col] = value;
        }
        rows.push(row);
    }
    if rows.is_empty() {
        return Err(Error::input(format!("{source}: the file holds no rows")));
    }
    Ok(rows)
}

/// Read a lab file of four columns.
pub fn read_rows(path: &Path) -> Result<Vec<[f64; 4]>> {
    let text = crate::files::read_text(path)?;
    parse_rows(&text, &path.display().to_string())
}

/// Number of fields on the first non-empty line (0 for an empty text).
pub(crate) fn column_count(text: &str) -> usize {
    text.lines()
        .map(str::trim)
        .find(|l| !l.is_empty())
        .map_or(0, |l| l.split_whitespace().count())
}

/// Format one row as the lab does: four numbers, 6 decimals, single spaces.
pub(crate) fn format_row(row: &[f64; 4]) -> String {
    format!("{:.6} {:.6} {:.6} {:.6}", row[0], row[1], row[2], row[3])
}

/// Write rows in the lab's format.
pub fn write_rows(out: &mut dyn Write, rows: &[[f64; 4]]) -> std::io::Result<()> {
    for row in rows {
        writeln!(out, "{}", format_row(row))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_formats_rows() {
        let rows = parse_rows("0.1 0.2 0.3 -0.4\n\n1 2 3 4\n", "t.txt").unwrap();
        assert_eq!(rows, vec![[0.1, 0.2, 0.3, -0.4], [1.0, 2.0, 3.0, 4.0]]);
        assert_eq!(format_row(&rows[0]), "0.100000 0.200000 0.300000 -0.400000");
    }

    #[test]
    fn bad_rows_name_file_and_line() {
        let e = parse_rows("1 2 3 4\n1 2 3\n", "f.txt").unwrap_err();
        assert!(e.to_string().starts_with("f.txt:2:"), "{e}");
        let e = parse_rows("1 2 x 4\n", "f.txt").unwrap_err();
        assert!(e.to_string().contains("f.txt:1: column 3: 'x'"), "{e}");
        let e = parse_rows("1 2 NaN 4\n", "f.txt").unwrap_err();
        assert!(e.to_string().contains("not a finite"), "{e}");
        assert!(parse_rows("\n", "f.txt").is_err());
    }
}
