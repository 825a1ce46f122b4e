//! What people look at and what the controller runs: plots, the HTML report, lab-format export.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod check_tables;
pub mod export;
pub mod figures;
pub mod fs;
pub mod html;
pub mod plot;
pub mod questions;
pub mod sections;
pub mod session;
pub mod study_tables;
pub mod table;
pub mod text;
