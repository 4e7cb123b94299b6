//! Links the binaries as position-dependent executables (`-no-pie`): a PIE's start-up has the
//! dynamic loader apply some 13 600 relative relocations and fault in the pages they write,
//! about a tenth of a short `flapwing simulate`'s CPU (docs/model.md §19). The library and the
//! tests are built as before.

fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg-bins=-no-pie");
    }
}
