//! A recording given as a path: one MCAP file, or a bag folder (what `--record-split-size` and
//! `--record-split-duration` write, or `ros2 bag record` with the mcap storage) whose files are
//! read as one recording, in order ([`super::parts`]).
//!
//! Which files, in which order:
//! - a folder with a rosbag2 `metadata.yaml`: its `relative_file_paths`, in the order listed (as
//!   rosbag2 reads them). A listed file that is missing is an error naming it (or, asked to
//!   skip damage, left out as a part that does not open is). The part the
//!   recorder had open when it stopped (a crash: `NAME_N.mcap` after the listed `NAME_N-1.mcap`;
//!   the recorder lists a part once it is finished) is read after them, as a crashed file; any
//!   other `.mcap` file not listed is named in a note and not read;
//! - a folder without one (a recorder that crashed in its first part, or files copied together):
//!   its `*.mcap` files in name order, numbers compared as numbers (`run_2` before `run_10`).

use super::BagError;
use super::parts::{Parts, Recording};
use super::reader::Bag;
use std::cmp::Ordering;
use std::path::{Path, PathBuf};

/// The files of a folder, in reading order, and what was found beside them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Listing {
    pub files: Vec<PathBuf>,
    /// True if the order is `metadata.yaml`'s, false if it is the files' names.
    pub from_metadata_yaml: bool,
    /// What the reader should know about the listing (files not listed, a crashed open part).
    pub notes: Vec<String>,
}

/// `a` before `b` by name, runs of digits compared as numbers.
pub fn natural_order(a: &str, b: &str) -> Ordering {
    let (mut x, mut y) = (a.as_bytes(), b.as_bytes());
    loop {
        match (x.first(), y.first()) {
            (None, None) => return a.cmp(b),
            (None, Some(_)) => return Ordering::Less,
            (Some(_), None) => return Ordering::Greater,
            (Some(p), Some(q)) if p.is_ascii_digit() && q.is_ascii_digit() => {
                let m = x.iter().take_while(|c| c.is_ascii_digit()).count();
                let n = y.iter().take_while(|c| c.is_ascii_digit()).count();
                let (dx, dy) = (trim_zeros(&x[..m]), trim_zeros(&y[..n]));
                let by_value = dx.len().cmp(&dy.len()).then_with(|| dx.cmp(dy));
                if by_value != Ordering::Equal {
                    return by_value;
                }
                (x, y) = (&x[m..], &y[n..]);
            }
            (Some(p), Some(q)) => {
                if p != q {
                    return p.cmp(q);
                }
                (x, y) = (&x[1..], &y[1..]);
            }
        }
    }
}

fn trim_zeros(digits: &[u8]) -> &[u8] {
    let zeros = digits.iter().take_while(|&&c| c == b'0').count();
    &digits[zeros..]
}

/// `NAME_N.mcap` → `NAME_{N+1}.mcap`: the part a recorder opens after `NAME_N.mcap`.
fn next_part_name(name: &str) -> Option<String> {
    let stem = name.strip_suffix(".mcap")?;
    let (base, n) = stem.rsplit_once('_')?;
    let n: usize = n.parse().ok()?;
    Some(format!("{base}_{}.mcap", n + 1))
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> BagError + '_ {
    move |source| BagError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The `.mcap` files directly in `dir`, in natural name order.
fn mcap_files(dir: &Path) -> Result<Vec<String>, BagError> {
    let mut names = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io_error(dir))? {
        let entry = entry.map_err(io_error(dir))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        if name.ends_with(".mcap") && entry.path().is_file() {
            names.push(name);
        }
    }
    names.sort_by(|a, b| natural_order(a, b));
    Ok(names)
}

/// The files of the bag folder `dir`, in the order they are read (see the module's rules).
pub fn list(dir: &Path) -> Result<Listing, BagError> {
    let on_disk = mcap_files(dir)?;
    let yaml_path = dir.join("metadata.yaml");
    if !yaml_path.exists() {
        if on_disk.is_empty() {
            return Err(BagError::Format(format!(
                "{}: a folder with neither a metadata.yaml nor .mcap files",
                dir.display()
            )));
        }
        return Ok(Listing {
            files: on_disk.iter().map(|n| dir.join(n)).collect(),
            from_metadata_yaml: false,
            notes: vec![format!(
                "{}: no metadata.yaml; reading its {} .mcap file(s) in name order",
                dir.display(),
                on_disk.len()
            )],
        });
    }
    let text = std::fs::read_to_string(&yaml_path).map_err(io_error(&yaml_path))?;
    let mut listed = super::rosbag2::relative_file_paths(&text)
        .map_err(|reason| BagError::Format(format!("{}: {reason}", yaml_path.display())))?;
    if listed.is_empty() && on_disk.is_empty() {
        return Err(BagError::Format(format!(
            "{}: lists no files",
            yaml_path.display()
        )));
    }
    let mut notes = Vec::new();
    let open_part = match listed.last() {
        Some(last) => next_part_name(last),
        None => on_disk.first().cloned(),
    };
    if let Some(open) = open_part.filter(|n| on_disk.contains(n) && !listed.contains(n)) {
        notes.push(format!(
            "{}: not in metadata.yaml, read after the listed files: the part the recorder had open when it stopped",
            dir.join(&open).display()
        ));
        listed.push(open);
    }
    for name in on_disk.iter().filter(|n| !listed.contains(n)) {
        notes.push(format!(
            "{}: not in metadata.yaml, not read",
            dir.join(name).display()
        ));
    }
    Ok(Listing {
        files: listed.iter().map(|n| dir.join(n)).collect(),
        from_metadata_yaml: true,
        notes,
    })
}

/// A part left out of a recording read with `--skip-damaged` because it could not be opened.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct LeftOut {
    pub file: String,
    pub reason: String,
    /// The index (among the parts read) of the part after it: what follows a gap.
    pub before: usize,
}

/// A recording opened from a path: one file, or the files of a bag folder.
pub struct BagSet {
    path: PathBuf,
    bags: Vec<Bag>,
    listing: Option<Listing>,
    left_out: Vec<LeftOut>,
}

impl BagSet {
    /// Opens the file or folder at `path`. A part that cannot be opened is an error naming it,
    /// or (`skip_damaged`) is left out and listed in [`BagSet::left_out`].
    pub fn open(path: &Path, skip_damaged: bool) -> Result<Self, BagError> {
        if !path.is_dir() {
            return Ok(Self {
                path: path.to_path_buf(),
                bags: vec![Bag::open(path)?],
                listing: None,
                left_out: Vec::new(),
            });
        }
        let listing = list(path)?;
        let mut bags = Vec::with_capacity(listing.files.len());
        let mut left_out = Vec::new();
        for file in &listing.files {
            let opened = if file.is_file() || !listing.from_metadata_yaml {
                Bag::open(file)
            } else {
                Err(BagError::MissingPart {
                    path: file.clone(),
                    listing: path.join("metadata.yaml"),
                })
            };
            match opened {
                Ok(b) => bags.push(b),
                Err(e) if skip_damaged => left_out.push(LeftOut {
                    file: file.display().to_string(),
                    reason: e.to_string(),
                    before: bags.len(),
                }),
                Err(e) => return Err(e),
            }
        }
        if bags.is_empty() {
            return Err(BagError::Format(format!(
                "{}: none of its {} file(s) opens",
                path.display(),
                listing.files.len()
            )));
        }
        Ok(Self {
            path: path.to_path_buf(),
            bags,
            listing: Some(listing),
            left_out,
        })
    }

    /// The file or folder given.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The files opened, in order.
    pub fn bags(&self) -> &[Bag] {
        &self.bags
    }

    /// How a folder's files were found (None for a single file).
    pub fn listing(&self) -> Option<&Listing> {
        self.listing.as_ref()
    }

    pub fn is_folder(&self) -> bool {
        self.listing.is_some()
    }

    /// Parts that could not be opened, left out (only when asked to skip damage).
    pub fn left_out(&self) -> &[LeftOut] {
        &self.left_out
    }
}

impl Recording for BagSet {
    fn parts(&self) -> Parts<'_> {
        Parts::new(&self.path, self.bags.iter().collect())
            .with_gaps(self.left_out.iter().map(|l| l.before).collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_names_sort_as_numbers() {
        let mut names = vec![
            "run_10.mcap",
            "run_2.mcap",
            "run_0.mcap",
            "run_02.mcap",
            "a.mcap",
        ];
        names.sort_by(|a, b| natural_order(a, b));
        assert_eq!(
            names,
            [
                "a.mcap",
                "run_0.mcap",
                "run_02.mcap",
                "run_2.mcap",
                "run_10.mcap"
            ]
        );
        assert_eq!(next_part_name("run_9.mcap").as_deref(), Some("run_10.mcap"));
        assert_eq!(next_part_name("run.mcap"), None);
    }
}
