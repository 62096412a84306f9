//! What both sides of the FMI 2.0 C ABI share: the C types of `fmi2TypesPlatform.h` and
//! `fmi2FunctionTypes.h` ([`types`], re-exported at the root), `fmuResourceLocation` file URIs
//! ([`uri`]) and lossless-enough C strings ([`cstring_lossy`]). The export layer (`fmu`) and the
//! importer (`fmi2-import`) both depend on this crate and on nothing of each other.
#![warn(missing_docs)]

pub mod types;
pub mod uri;

pub use types::*;
pub use uri::{UriError, file_uri_to_path, path_to_file_uri};

use std::ffi::CString;

/// A C string of `s`; interior NULs become U+FFFD instead of failing.
pub fn cstring_lossy(s: &str) -> CString {
    CString::new(s.replace('\0', "\u{FFFD}")).expect("no interior NUL after replace")
}
