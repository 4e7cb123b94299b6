//! What the commands that read recordings say about damage, on stderr after their own report:
//! each damaged chunk a read left out, the unreadable end of a finished file, a summary read
//! around, a data section that fails its CRC.

use flapwing::bag::BagError;
use flapwing::bag::folder::BagSet;
use flapwing::bag::integrity::{CrcCheck, DamagedChunk, skipped_summary};
use flapwing::bag::reader::{Bag, Damage};
use std::path::Path;

/// The `--skip-damaged` help, shared by the commands that have the flag.
pub const SKIP_HELP: &str = "Go on past a damaged chunk (one that fails its CRC) without its messages, and list at the end what was left out. Default: stop with exit code 1 before any output.";

/// True if `e` reports damage in a recording (exit code 1).
pub fn is_damage(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<BagError>()
            .is_some_and(BagError::is_damage)
    })
}

/// A summary that could not be used: the file was read record by record instead.
pub fn warn_summary(bag: &Bag) {
    if let (Some(e), true) = (bag.summary_error(), bag.has_footer()) {
        eprintln!(
            "flapwing: warning: {}: its summary is unusable ({e}); read record by record instead (`flapwing repair` writes a copy with a whole summary)",
            bag.path().display()
        );
    }
}

/// Before a read of a file or folder: each file's unusable summary, what was found beside a
/// folder's listed files, and the files left out because they would not open.
pub fn warn_set(set: &BagSet) {
    for bag in set.bags() {
        warn_summary(bag);
    }
    for note in set
        .listing()
        .map(|l| l.notes.as_slice())
        .unwrap_or_default()
    {
        eprintln!("flapwing: note: {note}");
    }
    for l in set.left_out() {
        eprintln!("flapwing: warning: skipped {}: {}", l.file, l.reason);
    }
}

/// What a read that skipped damage left out.
pub fn report_skipped(
    path: &Path,
    skipped: &[DamagedChunk],
    lost: Option<&Damage>,
    data: CrcCheck,
) {
    let file = path.display();
    for c in skipped {
        eprintln!("flapwing: warning: {file}: skipped {c}");
    }
    if !skipped.is_empty() {
        eprintln!("flapwing: warning: {file}: {}", skipped_summary(skipped));
    }
    if let Some(d) = lost {
        eprintln!(
            "flapwing: warning: {file}: skipped the unreadable rest of the file, {} bytes from byte {} on ({})",
            d.unreadable_bytes, d.offset, d.reason
        );
    }
    if data == CrcCheck::Unreadable {
        eprintln!(
            "flapwing: warning: {file}: its data end record is damaged: the data section's CRC cannot be checked"
        );
    }
    if let CrcCheck::Invalid { recorded, computed } = data {
        if skipped.is_empty() {
            eprintln!(
                "flapwing: warning: {file}: the data section fails its CRC (recorded {recorded:08x}, computed {computed:08x}) although every chunk is whole: a record outside the chunks (header, metadata, schema, channel, chunk header or message index) is damaged; read on as asked"
            );
        } else {
            eprintln!(
                "flapwing: warning: {file}: the data section fails its CRC too, as the damaged chunks make it (damage elsewhere cannot be told apart)"
            );
        }
    }
}
