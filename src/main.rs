//! The `pkm` binary: see `pkm --help`.

fn main() {
    std::process::exit(pkm::cli::main_with_args(std::env::args_os()));
}
