//! `evld`: simulate an EV over a driving cycle and calibrate motor loss models.
//!
//! The command line over the `evld` library: parse (clap, in `args`), convert the arguments
//! into the library's settings (`settings`), call the library, print. `main` prints the
//! error chain and exits 2 on error.
#![forbid(unsafe_code)]

mod args;
mod calibrate;
mod certify;
mod commands;
mod commit;
mod settings;
mod simulate;
mod text_table;

use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = args::parse();
    commit::remove_temporaries_on_signal();
    if let Some(mb) = cli.max_input_mb {
        evld::io::set_max_input_bytes(mb.saturating_mul(1_000_000));
    }
    let result = match cli.command {
        args::Command::Simulate(a) => simulate::run(&a),
        args::Command::Calibrate(a) => calibrate::run(&a),
        args::Command::Tune(a) => commands::tune(&a),
        args::Command::Standin(a) => commands::standin(&a),
        args::Command::Bundled(a) => commands::bundled(&a),
        args::Command::Export(a) => commands::export(&a),
        args::Command::Scale(a) => commands::scale(&a),
        args::Command::Sweep(a) => commands::sweep(&a),
        args::Command::Certify(a) => certify::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            let mut said = error.to_string();
            eprintln!("error: {}", printable(&said));
            for cause in error.chain().skip(1) {
                // A cause the message above already ends with (an I/O error's reason) is not
                // said twice.
                let text = cause.to_string();
                if !said.ends_with(&text) {
                    eprintln!("  caused by: {}", printable(&text));
                }
                said = text;
            }
            ExitCode::from(2)
        }
    }
}

/// Print the library's warnings on stderr: `note: …` for information, `warning: …` else.
fn print_warnings(warnings: &[evld::Warning]) {
    for w in warnings {
        let text = printable(&w.text);
        if w.is_note() {
            eprintln!("note: {text}");
        } else {
            eprintln!("warning: {text}");
        }
    }
}

/// `text` safe for a terminal: control characters (a file name's newline or escape
/// sequence, a NUL) written as `\u{1b}`-style escapes, so that a message cannot break its
/// line or drive the terminal; a message's own continuation lines (a line break followed by
/// two spaces, as `no bundled cycle could be run:` lists its reasons) stay.
fn printable(text: &str) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(char::is_control) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len() + 16);
    for (i, c) in text.char_indices() {
        if c == '\n' && text[i + 1..].starts_with("  ") || !c.is_control() {
            out.push(c);
        } else {
            out.extend(c.escape_unicode());
        }
    }
    std::borrow::Cow::Owned(out)
}

/// Print a line to stdout; a closed pipe (`evld ... | head`) ends output quietly.
#[macro_export]
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout().lock(), $($arg)*);
    }};
}
