//! `flapwing inspect FILE.mcap`: what a recording holds (like `ros2 bag info`), whether the
//! writer finished it, and its metadata records, from the summary alone. `--verify` reads every
//! chunk and checks every CRC (like `mcap doctor`): exit code 1 if anything is damaged.
//! `--json` for scripts. A bag folder (a split recording) is reported as one recording, topics
//! summed over its files, then file by file (`--verify` checks each).

use anyhow::Result;
use clap::Args as ClapArgs;
use flapwing::bag::folder::BagSet;
use flapwing::bag::inspect::{self, BagInfo, FolderInfo, TopicInfo, Verification};
use flapwing::bag::integrity::CrcCheck;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(ClapArgs, Debug)]
pub struct Args {
    /// The recording: a file, or a bag folder (its files as one recording).
    #[arg(value_name = "FILE.mcap|FOLDER")]
    file: PathBuf,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// Read every chunk and check every CRC (chunks, data section, summary, attachments), and
    /// report each damaged chunk; exit code 1 if anything is damaged or unreadable.
    #[arg(long)]
    verify: bool,
}

pub fn run(args: Args) -> Result<ExitCode> {
    if args.file.is_dir() {
        let set = BagSet::open(&args.file, false)?;
        let info = inspect::folder_info(&set, args.verify);
        if args.json {
            println!("{}", serde_json::to_string_pretty(&info)?);
        } else {
            print!("{}", render_folder(&info));
        }
        return Ok(match info.whole() {
            Some(false) => ExitCode::from(1),
            _ => ExitCode::SUCCESS,
        });
    }
    let info = inspect::inspect(&args.file, args.verify)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
    } else {
        print!("{}", render(&info));
    }
    Ok(match &info.verification {
        Some(v) if !v.whole() => ExitCode::from(1),
        _ => ExitCode::SUCCESS,
    })
}

fn size(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    let mut v = bytes as f64;
    let mut unit = "B";
    for u in UNITS {
        if v < 1024.0 {
            break;
        }
        v /= 1024.0;
        unit = u;
    }
    if unit == "B" {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {unit} ({bytes} bytes)")
    }
}

/// A metadata value on one line: long or multi-line values as their first line and length.
fn short_value(v: &str) -> String {
    const MAX: usize = 72;
    let first = v.lines().next().unwrap_or("");
    let lines = v.lines().count();
    if lines <= 1 && v.chars().count() <= MAX {
        return v.to_owned();
    }
    let head: String = first.chars().take(MAX).collect();
    let cut = if head.len() < first.len() { "..." } else { "" };
    format!("{head}{cut}  [{} bytes, {lines} lines]", v.len())
}

fn render_verification(out: &mut String, v: &Verification) {
    let mut put = |k: &str, v: String| line(out, k, v);
    let crcs = format!(
        "summary {}, data section {}, {} chunk(s) whole{}",
        v.summary_crc,
        v.data_section_crc,
        v.chunks_whole,
        if v.chunks_without_crc > 0 {
            format!(
                " ({} written without a CRC: not checkable)",
                v.chunks_without_crc
            )
        } else {
            String::new()
        }
    );
    put("CRCs:", crcs);
    for c in &v.damaged_chunks {
        put("Damaged:", c.to_string());
    }
    for a in &v.damaged_attachments {
        put("Damaged:", a.clone());
    }
    if let Some(e) = &v.read_error {
        put("Unreadable:", e.clone());
    }
    let verdict = if v.whole() {
        format!("whole: every chunk read, {} messages", v.messages)
    } else {
        let mut what = Vec::new();
        if !v.damaged_chunks.is_empty() {
            what.push(format!("{} damaged chunk(s)", v.damaged_chunks.len()));
        }
        if !v.damaged_attachments.is_empty() {
            what.push(format!(
                "{} damaged attachment(s)",
                v.damaged_attachments.len()
            ));
        }
        if let Some(d) = &v.unreadable {
            what.push(format!("unreadable from byte {} on", d.offset));
        }
        if v.summary_crc.is_invalid() || v.summary_error.is_some() {
            what.push("summary unusable".into());
        }
        if let CrcCheck::Invalid { .. } = v.data_section_crc {
            what.push("data section CRC fails".into());
        }
        if v.read_error.is_some() {
            what.push("a read error".into());
        }
        format!(
            "DAMAGED: {}; {} messages readable",
            what.join(", "),
            v.messages
        )
    };
    put("Verified:", verdict);
}

/// The topic table of a file or a folder; a folder's topics may come from files of several
/// formats, so it leaves the serialization format out.
fn render_topics(out: &mut String, topics: &[TopicInfo], with_format: bool) {
    out.push_str(&format!("Topics:            {}\n", topics.len()));
    let width = topics.iter().map(|t| t.name.len()).max().unwrap_or(0);
    let twidth = topics.iter().map(|t| t.type_name.len()).max().unwrap_or(0);
    for t in topics {
        let type_name = if t.type_name.is_empty() {
            "-"
        } else {
            &t.type_name
        };
        let format = if with_format {
            format!("{}  ", t.serialization_format)
        } else {
            String::new()
        };
        out.push_str(&format!(
            "  {:<width$}  {:<twidth$}  {:>8} msgs  {:>11}  {format}{}\n",
            t.name,
            type_name,
            t.messages,
            t.rate_hz.map_or("-".to_owned(), |r| format!("{r:.3} Hz")),
            t.qos_summary(),
        ));
    }
}

/// One `Key:  value` line of the report, values in one column.
fn line(out: &mut String, key: &str, value: String) {
    out.push_str(&format!("{key:<19}{value}\n"));
}

/// Duration, start and end (UTC and nanoseconds), or "-" where a recording has no messages.
fn render_span(
    out: &mut String,
    duration_ns: u64,
    start: Option<(&str, u64)>,
    end: Option<(&str, u64)>,
) {
    line(
        out,
        "Duration:",
        format!("{:.9} s", duration_ns as f64 * 1e-9),
    );
    match (start, end) {
        (Some((s, sn)), Some((e, en))) => {
            line(out, "Start:", format!("{s} ({sn} ns)"));
            line(out, "End:", format!("{e} ({en} ns)"));
        }
        _ => {
            line(out, "Start:", "-".into());
            line(out, "End:", "-".into());
        }
    }
}

fn render(info: &BagInfo) -> String {
    let mut out = String::new();
    line(&mut out, "File:", info.file.clone());
    line(&mut out, "Size:", size(info.size_bytes));
    line(
        &mut out,
        "Profile:",
        format!(
            "{} (written by {})",
            info.header.profile, info.header.library
        ),
    );
    let state = match (&info.damage, info.finished) {
        (None, true) => "finished".to_owned(),
        (None, false) => format!(
            "unfinished (no summary), but every message is readable ({}); run `flapwing repair` for a finished copy",
            info.readable_messages
        ),
        (Some(d), finished) => format!(
            "{}: {} messages readable; {} (byte {} of {}); run `flapwing repair {} OUT.mcap` to recover them into a finished file",
            if finished {
                "damaged"
            } else {
                "UNFINISHED (crashed?)"
            },
            info.readable_messages,
            d.reason,
            d.offset,
            info.size_bytes,
            info.file
        ),
    };
    line(&mut out, "State:", state);
    if let Some(e) = &info.summary_error {
        line(
            &mut out,
            "Summary:",
            format!("unusable ({e}); the file was read record by record"),
        );
    }
    match &info.verification {
        None => line(
            &mut out,
            "CRCs:",
            format!(
                "summary {}; chunks not read (`--verify` reads and checks every one)",
                info.summary_crc
            ),
        ),
        Some(v) => render_verification(&mut out, v),
    }
    for c in &info.damaged_chunks {
        line(&mut out, "Damaged:", c.to_string());
    }
    line(
        &mut out,
        "Storage:",
        format!(
            "mcap, {} chunk(s), compression {}",
            info.chunks,
            if info.compression.is_empty() {
                "-".to_owned()
            } else {
                info.compression.join(", ")
            }
        ),
    );
    render_span(
        &mut out,
        info.duration_ns,
        info.start_utc.as_deref().zip(info.start_ns),
        info.end_utc.as_deref().zip(info.end_ns),
    );
    line(&mut out, "Messages:", info.messages.to_string());
    render_topics(&mut out, &info.topics, true);
    out.push_str(&format!("Metadata records:  {}\n", info.metadata.len()));
    for m in &info.metadata {
        out.push_str(&format!("  {}\n", m.name));
        for (k, v) in &m.entries {
            out.push_str(&format!("    {k}: {}\n", short_value(v)));
        }
    }
    if info.attachments > 0 {
        out.push_str(&format!("Attachments:       {}\n", info.attachments));
    }
    out
}

/// The state of one file in a word or two.
fn file_state(info: &BagInfo) -> String {
    let state = match (&info.damage, info.finished) {
        (None, true) => "finished".to_owned(),
        (None, false) => "unfinished, every message readable".to_owned(),
        (Some(d), true) => format!("damaged from byte {}", d.offset),
        (Some(d), false) => format!("UNFINISHED (crashed?) from byte {}", d.offset),
    };
    match info.verification.as_ref().map(Verification::whole) {
        Some(true) => format!("{state}, verified whole"),
        Some(false) => format!(
            "{state}, DAMAGED (`flapwing inspect --verify {}`)",
            info.file
        ),
        None => state,
    }
}

fn render_folder(info: &FolderInfo) -> String {
    let mut out = String::new();
    line(&mut out, "Folder:", info.folder.clone());
    line(
        &mut out,
        "Files:",
        format!("{} (in the order of {})", info.files.len(), info.order),
    );
    line(&mut out, "Size:", size(info.size_bytes));
    for n in &info.notes {
        line(&mut out, "Note:", n.clone());
    }
    for l in &info.left_out {
        line(&mut out, "Left out:", format!("{}: {}", l.file, l.reason));
    }
    render_span(
        &mut out,
        info.duration_ns,
        info.start_utc.as_deref().zip(info.start_ns),
        info.end_utc.as_deref().zip(info.end_ns),
    );
    let yaml = match info.metadata_yaml_messages {
        Some(n) if n == info.messages => " (as metadata.yaml says)".to_owned(),
        Some(n) => format!(" (metadata.yaml says {n})"),
        None => String::new(),
    };
    line(&mut out, "Messages:", format!("{}{yaml}", info.messages));
    render_topics(&mut out, &info.topics, false);
    out.push_str("Files in order:\n");
    for f in &info.files {
        out.push_str(&format!(
            "  {}  {}  {} msgs  {}\n",
            f.file,
            size(f.size_bytes),
            f.messages,
            file_state(f)
        ));
    }
    if let Some(whole) = info.whole() {
        line(
            &mut out,
            "Verified:",
            if whole {
                format!(
                    "whole: every chunk of every file read, {} messages",
                    info.messages
                )
            } else {
                "DAMAGED: see the files above (`flapwing inspect --verify FILE` for each)"
                    .to_owned()
            },
        );
    }
    out
}
