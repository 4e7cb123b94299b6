//! Temporary directories for the tests: removed when the test passes, kept and named on
//! stderr when it fails, so that a failure's files can still be read.

use std::ops::Deref;
use std::path::Path;

/// A fresh directory `flapwing-TAG-XXXXXX` under the system's temporary directory; it derefs
/// to its path. Hold it for as long as its files are used: `scratch("x").join("f")` would
/// remove the directory at the end of the statement.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    pub fn new(tag: &str) -> Self {
        let dir = tempfile::Builder::new()
            .prefix(&format!("flapwing-{tag}-"))
            .tempdir()
            .expect("temp dir");
        Scratch(dir)
    }
}

impl Deref for Scratch {
    type Target = Path;

    fn deref(&self) -> &Path {
        self.0.path()
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.disable_cleanup(true);
            eprintln!("the test's files are kept in {}", self.0.path().display());
        }
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        self.0.path()
    }
}
