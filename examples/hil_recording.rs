//! Writes a recording of the node's shape with a board in the loop, as long as asked, for
//! measuring what `replay --to-node` of a long HIL run costs (benches/README.md): a real rig fed
//! a drive frame every 1 ms tick (tests/bag_common/hil_like.rs, the recordings the rerun tests
//! use), a sample every 4 steps (about the node's default 1 kHz), in zstd chunks closed every
//! 100 ms. The rerun reproduces it exactly (exit code 0).
//!
//! `cargo run --release --example hil_recording -- OUT.mcap SECONDS [lockstep|wall]`

#[allow(dead_code)]
#[path = "../tests/bag_common/hil_like.rs"]
mod hil_like;

use flapwing::hil::Mode;
use hil_like::HilLike;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let (Some(out), Some(seconds)) = (args.get(1), args.get(2)) else {
        anyhow::bail!("usage: hil_recording OUT.mcap SECONDS [lockstep|wall]");
    };
    let mode = match args.get(3).map(String::as_str) {
        None | Some("lockstep") => Mode::Lockstep,
        Some("wall") => Mode::WallClock,
        Some(m) => anyhow::bail!("unknown mode {m}: lockstep or wall"),
    };
    let ticks = (seconds.parse::<f64>()? * 1000.0).round() as u64;
    let o = HilLike {
        ticks,
        mode,
        every: 4,
        chunk_every: 100,
        ..HilLike::default()
    };
    let file = std::fs::File::create(out)?;
    let messages = hil_like::write(std::io::BufWriter::with_capacity(1 << 20, file), &o);
    println!(
        "{out}: {messages} messages, {} bytes",
        std::fs::metadata(out)?.len()
    );
    Ok(())
}
