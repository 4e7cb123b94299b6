//! The binary's logger: what the library logs under the `flapwing` target, printed to stderr
//! as `flapwing: warning: ...` (info and above; `FLAPWING_LOG=debug` for more), and passed on to
//! the running node's `/rosout` ([`flapwing::ros::rosout`]).

use log::{Level, LevelFilter, Log, Metadata, Record};

struct Printer {
    level: LevelFilter,
}

impl Log for Printer {
    fn enabled(&self, m: &Metadata) -> bool {
        m.target().starts_with("flapwing") && m.level() <= self.level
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
        eprintln!("flapwing: {level}: {}", record.args());
        flapwing::ros::rosout::forward(record);
    }

    fn flush(&self) {}
}

/// Installs the logger (once, at start).
pub fn init() {
    let level = match std::env::var("FLAPWING_LOG").as_deref() {
        Ok("debug") => LevelFilter::Debug,
        Ok("trace") => LevelFilter::Trace,
        Ok("warn") => LevelFilter::Warn,
        Ok("error") => LevelFilter::Error,
        _ => LevelFilter::Info,
    };
    if log::set_boxed_logger(Box::new(Printer { level })).is_ok() {
        log::set_max_level(level);
    }
}
