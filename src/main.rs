//! The `muplc` command line. This is the only place, besides `report`, that
//! does file IO. The subcommands and the exit codes are in `cli`.

use std::process::ExitCode;

mod cli;

fn main() -> ExitCode {
    cli::main()
}
