//! CPU time of this process and of named threads (Linux `/proc`), for what the server costs.

/// CPU seconds used so far by this process, and by its threads named `thread` (Linux /proc).
pub fn cpu_seconds(thread: &str) -> (Option<f64>, Option<f64>) {
    let tick = 100.0; // USER_HZ on Linux
    let fields = |stat: &str| -> Option<f64> {
        // After the ")" closing the name: state is field 3; utime, stime are fields 14, 15.
        let rest = &stat[stat.rfind(')')? + 2..];
        let f: Vec<&str> = rest.split_whitespace().collect();
        Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / tick)
    };
    let process = std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| fields(&s));
    let mut server: Option<f64> = None;
    if let Ok(dir) = std::fs::read_dir("/proc/self/task") {
        for t in dir.flatten() {
            let comm = std::fs::read_to_string(t.path().join("comm")).unwrap_or_default();
            if comm.trim() == thread
                && let Some(s) = std::fs::read_to_string(t.path().join("stat"))
                    .ok()
                    .and_then(|s| fields(&s))
            {
                *server.get_or_insert(0.0) += s;
            }
        }
    }
    (process, server)
}
