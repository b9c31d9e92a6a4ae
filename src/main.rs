//! `evld`: simulate an EV over a driving cycle and calibrate motor loss models.
//!
//! `main` is thin: parse, run, print the error chain, exit 2 on error.
#![forbid(unsafe_code)]

mod calibrate;
mod cli;
mod cli_settings;
mod commit;
mod data;
mod export_cmd;
mod gearing;
mod simulate;
mod standin_cmd;
mod text_table;
mod tune_cmd;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    let result = match args.command {
        cli::Command::Simulate(a) => simulate::run(&a),
        cli::Command::Calibrate(a) => calibrate::run(&a),
        cli::Command::Tune(a) => tune_cmd::run(&a),
        cli::Command::Standin(a) => standin_cmd::run(&a),
        cli::Command::Export(a) => export_cmd::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}

/// Print a line to stdout; a closed pipe (`evld ... | head`) ends output quietly.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}
