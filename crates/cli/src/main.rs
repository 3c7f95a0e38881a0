//! `ecm-remodel`: everything is in the library ([`cli::main`]), which the Python package
//! shares.

fn main() -> std::process::ExitCode {
    cli::main()
}
