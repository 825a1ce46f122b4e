//! The command line's integration tests, in one test binary (one link instead of one per file):
//! each module tests one area, through the `pkm` binary and the library crates.

mod buildable;
mod certify;
mod check;
mod cli_model;
mod common;
mod design;
mod dynamics;
mod exercise;
mod hardening;
mod holes;
mod hostile;
mod lab_robot;
mod optimum;
mod report;
mod requests;
mod serve;
mod session;
mod wrench;
