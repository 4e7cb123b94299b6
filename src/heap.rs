//! The process's heap as glibc's malloc keeps it: what is in use and what it holds free, and
//! handing the free pages back. glibc keeps freed memory resident in its arenas (one per thread
//! that allocated, up to eight per core) and returns only the top of each; a long-running node
//! whose many threads allocate and free (DDS, the recorder) grows in resident memory that way
//! while its live heap stays flat (docs/soak.md). On other C libraries these do nothing.

/// glibc's figures for the whole heap (every arena), in bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HeapFigures {
    /// Bytes handed out and not yet freed (small chunks and mmap'd large ones).
    pub in_use: u64,
    /// Bytes freed but still held by the arenas (resident unless trimmed).
    pub free_held: u64,
    /// The arenas' size from the system (brk and arena mappings, not the large mmap'd chunks).
    pub arenas: u64,
}

/// The heap's figures now; `None` where the C library is not glibc.
pub fn figures() -> Option<HeapFigures> {
    imp::figures()
}

/// Returns the arenas' free pages to the system (glibc `malloc_trim(0)`: every arena, and
/// the free chunks inside them, not only the top). True if memory was released.
pub fn trim() -> bool {
    imp::trim()
}

/// Caps glibc's arenas at `n` (`mallopt(M_ARENA_MAX)`), unless the user chose a cap with
/// `MALLOC_ARENA_MAX`. Call it before threads start: a thread keeps the arena it was given.
/// Fewer arenas hold fewer partly used pages (docs/soak.md); the real-time loop does not
/// allocate, so it never waits on an arena's lock. True if the cap was set here.
pub fn limit_arenas(n: u16) -> bool {
    if std::env::var_os("MALLOC_ARENA_MAX").is_some() {
        return false;
    }
    imp::limit_arenas(n)
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
mod imp {
    use super::HeapFigures;

    pub fn limit_arenas(n: u16) -> bool {
        // SAFETY: mallopt only sets a malloc parameter; M_ARENA_MAX takes any positive count.
        unsafe { libc::mallopt(libc::M_ARENA_MAX, i32::from(n.max(1))) == 1 }
    }

    pub fn figures() -> Option<HeapFigures> {
        // SAFETY: mallinfo2 takes no arguments and returns a plain struct (glibc >= 2.33).
        let mi = unsafe { libc::mallinfo2() };
        Some(HeapFigures {
            in_use: (mi.uordblks + mi.hblkhd) as u64,
            free_held: mi.fordblks as u64,
            arenas: mi.arena as u64,
        })
    }

    pub fn trim() -> bool {
        // SAFETY: malloc_trim only takes the arenas' locks and madvises their free pages.
        unsafe { libc::malloc_trim(0) == 1 }
    }
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
mod imp {
    use super::HeapFigures;

    pub fn limit_arenas(_n: u16) -> bool {
        false
    }

    pub fn figures() -> Option<HeapFigures> {
        None
    }

    pub fn trim() -> bool {
        false
    }
}
