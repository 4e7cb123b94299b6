//! `flapwing::heap::limit_arenas`: with the cap at one arena, a new thread's small allocations
//! come from the main heap (the `[heap]` mapping) instead of an arena of its own. Each case
//! runs in a fresh child process (this binary again): the cap applies once, process-wide,
//! before threads start. `harness = false`: the test harness's own threads would take arenas.

use std::process::{Command, ExitCode};

/// Whether `addr` lies in this process's `[heap]` mapping (glibc's main arena, by brk).
fn in_main_heap(addr: usize) -> bool {
    let maps = std::fs::read_to_string("/proc/self/maps").expect("/proc/self/maps");
    maps.lines().filter(|l| l.ends_with("[heap]")).any(|l| {
        let range = l.split_whitespace().next().expect("range");
        let (a, b) = range.split_once('-').expect("a-b");
        let (a, b) = (
            usize::from_str_radix(a, 16).expect("hex"),
            usize::from_str_radix(b, 16).expect("hex"),
        );
        (a..b).contains(&addr)
    })
}

/// A new thread's 16 KiB block (well under the mmap threshold): in the main heap?
fn thread_block_in_main_heap() -> bool {
    std::thread::spawn(|| {
        let block = vec![1u8; 16 * 1024];
        in_main_heap(block.as_ptr() as usize)
    })
    .join()
    .expect("thread")
}

fn child(mode: &str) -> bool {
    let out = Command::new(std::env::current_exe().expect("this test binary"))
        .arg(mode)
        .env_remove("MALLOC_ARENA_MAX")
        .output()
        .expect("child");
    assert!(out.status.success(), "child {mode}: {out:?}");
    match String::from_utf8_lossy(&out.stdout).trim() {
        "main" => true,
        "own" => false,
        other => panic!("child {mode} said {other:?}"),
    }
}

fn main() -> ExitCode {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let say = |inside: bool| println!("{}", if inside { "main" } else { "own" });
    match mode.as_str() {
        "capped" => {
            assert!(flapwing::heap::limit_arenas(1), "mallopt refused");
            say(thread_block_in_main_heap());
        }
        "default" => say(thread_block_in_main_heap()),
        _ => {
            if !cfg!(all(target_os = "linux", target_env = "gnu")) {
                println!("heap_arenas: not glibc, nothing to test");
                return ExitCode::SUCCESS;
            }
            assert!(
                !child("default"),
                "a new thread used the main heap without the cap"
            );
            assert!(
                child("capped"),
                "a new thread took an arena of its own under the cap"
            );
            println!("heap_arenas: 2 passed");
        }
    }
    ExitCode::SUCCESS
}
