//! Result tables as data: each cell carries its text and what it says (feasible, infeasible, a
//! fallback), so Markdown, HTML and a notebook render the same table without reading text back.

use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// What a cell says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CellStatus {
    /// A label or a plain value.
    Plain,
    /// The value of a feasible layout.
    Feasible,
    /// No feasible layout.
    Infeasible,
    /// A fallback (e.g. the 7-variable layout where no 4-variable one exists).
    Fallback,
    /// A value to copy (a command line's argument): a page gives it a copy button.
    Copy,
}

/// One cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// The text shown.
    pub text: String,
    /// What it says.
    pub status: CellStatus,
}

impl Cell {
    /// A cell of this status.
    pub fn new(text: impl Into<String>, status: CellStatus) -> Cell {
        Cell {
            text: text.into(),
            status,
        }
    }
}

/// A table with a title, a header row, labelled rows and notes under it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Title (a Markdown heading).
    pub title: String,
    /// Column headers after the label column.
    pub header: Vec<Cell>,
    /// Rows: a label and one cell per column.
    pub rows: Vec<(String, Vec<Cell>)>,
    /// Notes under the table (one bullet each).
    pub notes: Vec<String>,
}

impl Table {
    /// The table as Markdown: a heading, a pipe table, then the notes as bullets.
    pub fn to_markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title);
        let head: Vec<&str> = self.header.iter().map(|c| c.text.as_str()).collect();
        let _ = writeln!(
            s,
            "| | {} |\n|---|{}",
            head.join(" | "),
            "---|".repeat(head.len())
        );
        for (label, cells) in &self.rows {
            let texts: Vec<&str> = cells.iter().map(|c| c.text.as_str()).collect();
            let _ = writeln!(s, "| {label} | {} |", texts.join(" | "));
        }
        if !self.notes.is_empty() {
            s.push('\n');
        }
        for n in &self.notes {
            let _ = writeln!(s, "- {n}");
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_shape() {
        let t = Table {
            title: "Table 2".into(),
            header: vec![Cell::new("tr1", CellStatus::Plain)],
            rows: vec![(
                "F 7v".into(),
                vec![Cell::new("1.5e5", CellStatus::Feasible)],
            )],
            notes: vec!["a note".into()],
        };
        assert_eq!(
            t.to_markdown(),
            "# Table 2\n\n| | tr1 |\n|---|---|\n| F 7v | 1.5e5 |\n\n- a note\n"
        );
    }
}
