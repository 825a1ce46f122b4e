//! The `pkm` binary: see `pkm --help`.

#![forbid(unsafe_code)]

mod cli;
mod serve;

fn main() {
    std::process::exit(cli::main_with_args(std::env::args_os()));
}
