//! Console lines on stderr in ROS 2's format, the nodes' own and RustDDS's log records, which are
//! for chasing DDS problems: `RUST_LOG=warn` (or error, info, debug, trace; `rustdds=debug` works
//! too, the level is what counts). RustDDS's are off by default: it logs every dropped best-effort
//! sample at info.

use log::{Level, LevelFilter, Log, Metadata, Record};

struct Stderr;

impl Log for Stderr {
    fn enabled(&self, metadata: &Metadata) -> bool {
        metadata.level() <= log::max_level()
    }

    fn log(&self, record: &Record) {
        // A node that shares its participant is asked about endpoints of its neighbours too
        // (see shell::matched): not knowing them is expected.
        if !self.enabled(record.metadata()) {
            return;
        }
        let text = record.args().to_string();
        if !text.contains("not known to node") {
            let level = match record.level() {
                Level::Error => "ERROR",
                Level::Warn => "WARN",
                Level::Info => "INFO",
                Level::Debug => "DEBUG",
                Level::Trace => "TRACE",
            };
            console(level, record.target(), &text);
        }
    }

    fn flush(&self) {}
}

/// One line on stderr in ROS 2's default console format, `[LEVEL] [seconds.nanoseconds] [name]:
/// message`, with the wall clock's time as rcutils gives it: a log read beside another's (or a
/// launcher's events) lines up by time.
pub fn console(level: &str, name: &str, message: &str) {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    eprintln!(
        "[{level}] [{}.{:09}] [{name}]: {message}",
        now.as_secs(),
        now.subsec_nanos()
    );
}

/// The level `RUST_LOG` asks for; `None` when unset or unreadable.
fn requested(value: &str) -> Option<LevelFilter> {
    let level = value.rsplit(['=', ',']).next()?.trim();
    level.parse().ok()
}

/// Installs the stderr logger once, if `RUST_LOG` asks for it.
pub fn install_from_env() {
    let Some(level) = std::env::var("RUST_LOG")
        .ok()
        .as_deref()
        .and_then(requested)
    else {
        return;
    };
    if log::set_logger(&Stderr).is_ok() {
        log::set_max_level(level);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_level() {
        assert_eq!(requested("warn"), Some(LevelFilter::Warn));
        assert_eq!(requested("rustdds=debug"), Some(LevelFilter::Debug));
        assert_eq!(requested("loud"), None);
    }
}
