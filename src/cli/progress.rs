//! Progress on standard error while long work runs (DESIGN.md §3, Progress): drawn when
//! standard error is a terminal, never on standard output, never with `--quiet`, and
//! always with `--progress always` (what the tests use). The library prints nothing: the
//! command counts what its sinks and loops see.

use std::io::{IsTerminal, Write};
use std::sync::OnceLock;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle, TermLike};

use hermite::{ChunkOut, Layout, Result, Sink};

/// `--progress`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum When {
    /// When standard error is a terminal.
    #[default]
    Auto,
    /// Always, on standard error, terminal or not.
    Always,
    /// Never.
    Never,
}

/// What the command line asked for: `--progress` and `--quiet`.
#[derive(Debug, Clone, Copy)]
struct Settings {
    when: When,
    quiet: bool,
}

static SETTINGS: OnceLock<Settings> = OnceLock::new();

/// Sets `--progress` and `--quiet` for the run, once, before any work.
pub fn configure(when: When, quiet: bool) {
    let _ = SETTINGS.set(Settings { when, quiet });
}

fn settings() -> Settings {
    SETTINGS.get().copied().unwrap_or(Settings {
        when: When::Auto,
        quiet: false,
    })
}

/// Whether `--quiet` asked for no closing summary line.
pub fn quiet() -> bool {
    settings().quiet
}

/// Where progress goes: standard error when someone watches it (`auto`, and `also`, the
/// caller's own condition, holds), or in any case with `--progress always`.
fn target(also: bool) -> Option<ProgressDrawTarget> {
    let s = settings();
    match s.when {
        _ if s.quiet => None,
        When::Never => None,
        When::Always => Some(ProgressDrawTarget::term_like_with_hz(Box::new(Stderr), 10)),
        When::Auto => (also && std::io::stderr().is_terminal())
            .then(|| ProgressDrawTarget::stderr_with_hz(10)),
    }
}

/// Whether standard output is a regular file (`> out.csv`): not a terminal, and not a pipe,
/// whose reader (`head`, `less`) most often shares the terminal progress would be drawn on.
pub fn stdout_is_a_file() -> bool {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        std::io::stdout()
            .as_fd()
            .try_clone_to_owned()
            .map(std::fs::File::from)
            .and_then(|f| f.metadata())
            .is_ok_and(|m| m.is_file())
    }
    #[cfg(not(unix))]
    {
        !std::io::stdout().is_terminal()
    }
}

/// A bar counting `unit`s up to `total`, with the rate and the time left; hidden when no
/// one watches. It clears itself when dropped.
pub fn bar(total: u64, unit: &str, also: bool) -> ProgressBar {
    let Some(target) = target(also) else {
        return ProgressBar::hidden();
    };
    let template = format!(
        "hermite: {{msg}} [{{bar:20}}] {{human_pos}} / {{human_len}} {unit}, {{rate}}, {{eta}} left"
    );
    let style = ProgressStyle::with_template(&template)
        .expect("the template is valid")
        .progress_chars("=> ")
        .with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{}/s", human(state.per_sec()));
            },
        );
    let bar = ProgressBar::with_draw_target(Some(total), target)
        .with_style(style)
        .with_finish(ProgressFinish::AndClear);
    bar.tick();
    bar
}

/// A spinner naming the step under way and the time it has taken, for work the command
/// cannot count; hidden when no one watches (`also` as for [`bar`]). It clears itself when
/// dropped.
pub fn spinner(message: String, also: bool) -> ProgressBar {
    let Some(target) = target(also) else {
        return ProgressBar::hidden();
    };
    let style = ProgressStyle::with_template("hermite: {spinner} {msg} ({elapsed})")
        .expect("the template is valid");
    let bar = ProgressBar::with_draw_target(None, target)
        .with_style(style)
        .with_message(message)
        .with_finish(ProgressFinish::AndClear);
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// A rate in thousands, millions or billions, or as it is.
fn human(rate: f64) -> String {
    match rate {
        r if r >= 1e9 => format!("{:.2} G", r / 1e9),
        r if r >= 1e6 => format!("{:.1} M", r / 1e6),
        r if r >= 1e3 => format!("{:.1} k", r / 1e3),
        r if r >= 10.0 => format!("{r:.0}"),
        r => format!("{r:.2}"),
    }
}

/// Passes chunks on to `inner`, counting their samples on a [`bar`].
pub struct Counted<'a, T> {
    inner: &'a mut dyn Sink<T>,
    also: bool,
    bar: Option<ProgressBar>,
}

impl<'a, T> Counted<'a, T> {
    /// Counts what goes into `inner`; `also` is the caller's condition for drawing it.
    pub fn new(inner: &'a mut dyn Sink<T>, also: bool) -> Self {
        Counted {
            inner,
            also,
            bar: None,
        }
    }
}

impl<T> Sink<T> for Counted<'_, T> {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        let bar = bar(layout.len() as u64, "samples", self.also);
        bar.set_message("evaluating");
        self.bar = Some(bar);
        self.inner.begin(layout)
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        self.inner.chunk(chunk)?;
        if let Some(bar) = &self.bar {
            bar.inc(chunk.samples.len() as u64);
        }
        Ok(())
    }
}

/// Standard error as indicatif's terminal, for `--progress always` where it is not one: the
/// same escape sequences a terminal gets, 80 columns.
#[derive(Debug)]
struct Stderr;

impl Stderr {
    fn put(&self, s: &str) -> std::io::Result<()> {
        std::io::stderr().write_all(s.as_bytes())
    }
}

impl TermLike for Stderr {
    fn width(&self) -> u16 {
        80
    }

    fn move_cursor_up(&self, n: usize) -> std::io::Result<()> {
        if n > 0 {
            self.put(&format!("\x1b[{n}A"))
        } else {
            Ok(())
        }
    }

    fn move_cursor_down(&self, n: usize) -> std::io::Result<()> {
        if n > 0 {
            self.put(&format!("\x1b[{n}B"))
        } else {
            Ok(())
        }
    }

    fn move_cursor_right(&self, n: usize) -> std::io::Result<()> {
        if n > 0 {
            self.put(&format!("\x1b[{n}C"))
        } else {
            Ok(())
        }
    }

    fn move_cursor_left(&self, n: usize) -> std::io::Result<()> {
        if n > 0 {
            self.put(&format!("\x1b[{n}D"))
        } else {
            Ok(())
        }
    }

    fn write_line(&self, s: &str) -> std::io::Result<()> {
        self.put(&format!("{s}\n"))
    }

    fn write_str(&self, s: &str) -> std::io::Result<()> {
        self.put(s)
    }

    fn clear_line(&self) -> std::io::Result<()> {
        self.put("\r\x1b[2K")
    }

    fn flush(&self) -> std::io::Result<()> {
        std::io::stderr().flush()
    }
}
