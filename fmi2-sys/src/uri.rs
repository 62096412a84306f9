//! `fmuResourceLocation`: a `file:` URI (RFC 8089) to a local path.

use std::path::PathBuf;

/// A resource location that is not a usable local `file:` URI.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("fmuResourceLocation `{uri}`: {reason}")]
pub struct UriError {
    /// The URI as passed.
    pub uri: String,
    /// What is wrong with it.
    pub reason: String,
}

/// Turn `file:///a/b%20c`, `file:/a/b`, `file://localhost/a/b` into `/a/b c`. A bare absolute
/// path is accepted too (some importers pass one). Other hosts and schemes are refused.
pub fn file_uri_to_path(uri: &str) -> Result<PathBuf, UriError> {
    let err = |reason: &str| UriError {
        uri: uri.to_string(),
        reason: reason.to_string(),
    };
    let rest = if let Some(r) = strip_prefix_ci(uri, "file:") {
        r
    } else if uri.starts_with('/') {
        return Ok(PathBuf::from(uri));
    } else {
        return Err(err("not a file: URI"));
    };
    let path = if let Some(after) = rest.strip_prefix("//") {
        // authority present
        let (host, path) = match after.find('/') {
            Some(i) => (&after[..i], &after[i..]),
            None => (after, "/"),
        };
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(err(&format!("host `{host}` is not local")));
        }
        path
    } else if rest.starts_with('/') {
        rest
    } else {
        return Err(err("path is not absolute"));
    };
    let decoded = percent_decode(path).ok_or_else(|| err("bad percent-encoding"))?;
    Ok(PathBuf::from(decoded))
}

fn strip_prefix_ci<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    if s.len() >= prefix.len() && s[..prefix.len()].eq_ignore_ascii_case(prefix) {
        Some(&s[prefix.len()..])
    } else {
        None
    }
}

fn percent_decode(s: &str) -> Option<String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Percent-encode a path as a `file:///` URI (for importers).
pub fn path_to_file_uri(path: &std::path::Path) -> String {
    let mut s = String::from("file://");
    for &c in path.to_string_lossy().as_bytes() {
        if c.is_ascii_alphanumeric() || b"/-._~".contains(&c) {
            s.push(c as char);
        } else {
            s.push_str(&format!("%{c:02X}"));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_of_file_uris() {
        let p = |s| file_uri_to_path(s).unwrap();
        assert_eq!(
            p("file:///tmp/x/resources"),
            PathBuf::from("/tmp/x/resources")
        );
        assert_eq!(
            p("file:/tmp/x/resources/"),
            PathBuf::from("/tmp/x/resources/")
        );
        assert_eq!(p("file://localhost/tmp/a"), PathBuf::from("/tmp/a"));
        assert_eq!(p("FILE:///tmp/a%20b/%C3%A9"), PathBuf::from("/tmp/a b/é"));
        assert_eq!(p("/plain/path"), PathBuf::from("/plain/path"));
        for bad in [
            "http://x/y",
            "file://server/share",
            "file:relative",
            "file:///a%zz",
            "rel",
        ] {
            assert!(file_uri_to_path(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn encode_decode_round_trip() {
        let path = std::path::Path::new("/tmp/dir with space/é#%");
        let uri = path_to_file_uri(path);
        assert!(uri.starts_with("file:///tmp/dir%20with%20space/"));
        assert_eq!(file_uri_to_path(&uri).unwrap(), path);
    }
}
