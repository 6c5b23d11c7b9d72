//! The `hermite` command line: parses arguments and hands them to [`cli`].

mod cli;

use clap::Parser;

fn main() -> std::process::ExitCode {
    quiet_lavapipe();
    end_quietly_on_closed_pipe();
    // Interrupted (Ctrl-C, SIGTERM): remove half-written outputs; destinations are untouched.
    let _ = ctrlc::set_handler(|| {
        hermite::io::remove_pending();
        eprintln!("hermite: interrupted; no output written");
        std::process::exit(130);
    });
    // Without RUST_LOG: warnings, but not the Vulkan loader's "Found no drivers!" (three
    // lines wgpu logs as errors) on a machine with no driver, where the command says in one
    // line what it does instead.
    let filter = "warn,wgpu_hal::vulkan::instance=off";
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(filter)).init();
    cli::run(cli::Cli::parse())
}

/// Mesa's lavapipe prints "XDG_RUNTIME_DIR is invalid or not set" on every instance when
/// that variable is unset: give it a private folder (0700, per user) before anything runs.
#[cfg(unix)]
fn quiet_lavapipe() {
    use std::os::unix::fs::{MetadataExt, PermissionsExt};
    if std::env::var_os("XDG_RUNTIME_DIR").is_some() {
        return;
    }
    let uid = std::fs::metadata("/proc/self").map_or(0, |m| m.uid());
    let dir = std::env::temp_dir().join(format!("hermite-runtime-{uid}"));
    let private = std::fs::create_dir_all(&dir)
        .and_then(|()| std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)));
    if private.is_ok() {
        #[expect(
            unsafe_code,
            reason = "set_var is sound here: no other thread exists yet"
        )]
        // SAFETY: called first thing in main, before any thread is spawned.
        unsafe {
            std::env::set_var("XDG_RUNTIME_DIR", &dir)
        };
    }
}

/// A reader that closes standard output early (`hermite eval in.json | head -2`) ends the
/// run as it ends `cat`: Rust ignores `SIGPIPE`, so that every later write would fail with
/// an error; the default action instead ends the process there, silently, status 141 in a
/// shell. Nothing is left to remove then: output to standard output has no temporary file,
/// and output to a file writes nothing to standard output.
#[cfg(unix)]
fn end_quietly_on_closed_pipe() {
    #[expect(
        unsafe_code,
        reason = "signal is sound here: no other thread exists yet, and SIG_DFL runs no code"
    )]
    // SAFETY: called first thing in main, before any thread is spawned; the default action
    // installs no handler.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Elsewhere a closed pipe is an error like any other.
#[cfg(not(unix))]
fn end_quietly_on_closed_pipe() {}

/// Elsewhere there is no lavapipe to quiet.
#[cfg(not(unix))]
fn quiet_lavapipe() {}
