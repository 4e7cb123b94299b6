//! Property tests of every parser (issue 15, section 3), with `proptest`: generated inputs, and
//! the seeds of every failure kept in `proptest-regressions/` as regression cases.

mod alloc;
mod cdr;
mod hil;
mod mcap_files;
mod msgdef;
mod params_file;
mod schemas;
