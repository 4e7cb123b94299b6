//! `flapwing::heap`: glibc's figures follow what is allocated, and a trim hands the free pages
//! inside the arenas back to the system (the node's memory over hours, docs/soak.md). Its own
//! test binary: resident memory is the process's, and no other test may allocate beside it.

#![cfg(all(target_os = "linux", target_env = "gnu"))]

use flapwing::heap;

/// VmRSS of this process in bytes.
fn resident() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").expect("/proc/self/status");
    let line = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .expect("VmRSS");
    line.split_whitespace()
        .nth(1)
        .unwrap()
        .parse::<u64>()
        .unwrap()
        * 1024
}

const BLOCK: usize = 64 * 1024; // below glibc's mmap threshold: from the arena
const BLOCKS: usize = 512; // 32 MiB

#[test]
fn figures_follow_allocations_and_trim_returns_free_pages() {
    let before = heap::figures().expect("glibc");
    // Touched blocks, then every other one freed: the holes are free chunks in the middle of
    // the arena, which free() never returns (only the arena's top).
    let mut blocks: Vec<Option<Vec<u8>>> = (0..BLOCKS)
        .map(|i| Some(vec![(i % 251) as u8 + 1; BLOCK]))
        .collect();
    let full = heap::figures().unwrap();
    assert!(
        full.in_use >= before.in_use + (BLOCKS * BLOCK) as u64 * 9 / 10,
        "in use {} -> {}",
        before.in_use,
        full.in_use
    );
    for b in blocks.iter_mut().step_by(2) {
        *b = None;
    }
    let holed = heap::figures().unwrap();
    let freed = (BLOCKS / 2 * BLOCK) as u64;
    assert!(
        holed.free_held >= freed * 9 / 10,
        "free held {}",
        holed.free_held
    );
    assert!(holed.in_use + freed * 9 / 10 <= full.in_use);

    let rss_holed = resident();
    assert!(heap::trim(), "nothing released");
    let rss_trimmed = resident();
    let after = heap::figures().unwrap();
    // The holes' pages are gone from RSS (less each chunk's header page), the live blocks stay.
    assert!(
        rss_holed - rss_trimmed >= freed * 3 / 4,
        "trim released {} of {} bytes freed",
        rss_holed - rss_trimmed,
        freed
    );
    assert!(
        after.in_use.abs_diff(holed.in_use) < BLOCK as u64,
        "in use moved"
    );
    let sum: u64 = blocks.iter().flatten().map(|b| b[0] as u64).sum();
    assert!(sum > 0);
}
