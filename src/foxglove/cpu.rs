//! CPU time of this process and of named threads (Linux `/proc`), for what the server costs.

/// USER_HZ on Linux: the unit of `/proc/*/stat`'s times.
const TICK: f64 = 100.0;

/// utime + stime of a `/proc/*/stat` line, s (10 ms resolution).
fn stat_seconds(stat: &str) -> Option<f64> {
    // After the ")" closing the name: state is field 3; utime, stime are fields 14, 15.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / TICK)
}

/// A thread's time on a CPU, s: `schedstat`'s nanoseconds where the kernel has them (a 10 ms
/// tick is a fifth of a 5 % figure over 10 s), else `stat`'s ticks.
fn thread_seconds(task: &std::path::Path) -> Option<f64> {
    let ns = std::fs::read_to_string(task.join("schedstat"))
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok());
    match ns {
        Some(ns) => Some(ns as f64 * 1e-9),
        None => stat_seconds(&std::fs::read_to_string(task.join("stat")).ok()?),
    }
}

/// CPU seconds used so far by this process, and by its threads named `thread` (Linux /proc).
pub fn cpu_seconds(thread: &str) -> (Option<f64>, Option<f64>) {
    let process = std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| stat_seconds(&s));
    let mut server: Option<f64> = None;
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for t in dir.flatten() {
            let comm = std::fs::read_to_string(t.path().join("comm")).unwrap_or_default();
            if comm.trim() == thread
                && let Some(s) = thread_seconds(&t.path())
            {
                *server.get_or_insert(0.0) += s;
            }
        }
    }
    (process, server)
}
