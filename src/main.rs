//! The `flik` binary: everything lives in [`flik::cli`].

fn main() {
    std::process::exit(flik::cli::main())
}
