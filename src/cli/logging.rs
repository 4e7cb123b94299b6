//! The binary's logger: what the library logs under the `flapwing` target, printed to stderr
//! as `flapwing: warning: ...` (info and above; `FLAPWING_LOG=debug` for more), and passed on to
//! the running node's `/rosout` ([`flapwing::ros::rosout`]). The DDS crates' own lines (RustDDS,
//! ros2-client) are printed only when asked, `FLAPWING_LOG_DDS=error|warn|info|debug|trace`:
//! they are many, and not ours to put on /rosout.

use log::{Level, LevelFilter, Log, Metadata, Record};

struct Printer {
    level: LevelFilter,
    dds: LevelFilter,
}

fn is_dds(target: &str) -> bool {
    target.starts_with("rustdds") || target.starts_with("ros2_client")
}

impl Log for Printer {
    fn enabled(&self, m: &Metadata) -> bool {
        if is_dds(m.target()) {
            m.level() <= self.dds
        } else {
            m.target().starts_with("flapwing") && m.level() <= self.level
        }
    }

    fn log(&self, record: &Record) {
        if !self.enabled(record.metadata()) {
            return;
        }
        let level = match record.level() {
            Level::Error => "error",
            Level::Warn => "warning",
            Level::Info => "info",
            Level::Debug => "debug",
            Level::Trace => "trace",
        };
        if is_dds(record.target()) {
            eprintln!("{}: {level}: {}", record.target(), record.args());
            return;
        }
        eprintln!("flapwing: {level}: {}", record.args());
        flapwing::ros::rosout::forward(record);
    }

    fn flush(&self) {}
}

/// Installs the logger (once, at start).
pub fn init() {
    let level = level_of("FLAPWING_LOG").unwrap_or(LevelFilter::Info);
    let dds = level_of("FLAPWING_LOG_DDS").unwrap_or(LevelFilter::Off);
    if log::set_boxed_logger(Box::new(Printer { level, dds })).is_ok() {
        log::set_max_level(level.max(dds));
    }
}

fn level_of(variable: &str) -> Option<LevelFilter> {
    match std::env::var(variable).as_deref() {
        Ok("trace") => Some(LevelFilter::Trace),
        Ok("debug") => Some(LevelFilter::Debug),
        Ok("info") => Some(LevelFilter::Info),
        Ok("warn") => Some(LevelFilter::Warn),
        Ok("error") => Some(LevelFilter::Error),
        _ => None,
    }
}
