//! The `spair` binary: a thin shell over [`spair::cli`].

fn main() -> std::process::ExitCode {
    match spair::cli::run() {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}
