//! The `hermite` command line: parses arguments and hands them to [`hermite::cli`].

use clap::Parser;

fn main() -> std::process::ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    hermite::cli::run(hermite::cli::Cli::parse())
}
