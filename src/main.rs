//! The `muplc` command line. This is the only place, besides `report`, that
//! does file IO.
//!
//! Exit codes: 0 success; 1 a stage could not finish or a check failed
//! (diagnostics in an ST file, verification of generated code); 2 bad input
//! (arguments, config, data files).

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    cli::main()
}
