//! `fmuResourceLocation` → a local path: percent-decoded, accepting `file:///path`,
//! `file:/path` and `file://localhost/path`; NULL, empty or non-file URIs give `None`.

use std::path::PathBuf;

/// The resource directory named by `uri`, if it is a local file URI.
pub fn resource_path(uri: Option<&str>) -> Option<PathBuf> {
    let uri = uri?.trim();
    let rest = uri
        .strip_prefix("file://localhost/")
        .map(|r| format!("/{r}"))
        .or_else(|| uri.strip_prefix("file:///").map(|r| format!("/{r}")))
        .or_else(|| {
            uri.strip_prefix("file:/")
                .filter(|r| !r.starts_with('/'))
                .map(|r| format!("/{r}"))
        })?;
    let decoded = percent_decode(&rest)?;
    Some(PathBuf::from(decoded))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_three_file_uri_spellings_are_accepted_and_decoded() {
        let want = Some(PathBuf::from("/tmp/my fmu/résources"));
        assert_eq!(
            resource_path(Some("file:///tmp/my%20fmu/r%C3%A9sources")),
            want
        );
        assert_eq!(
            resource_path(Some("file:/tmp/my%20fmu/r%C3%A9sources")),
            want
        );
        assert_eq!(
            resource_path(Some("file://localhost/tmp/my%20fmu/r%C3%A9sources")),
            want
        );
    }

    #[test]
    fn null_remote_and_malformed_uris_give_none() {
        assert_eq!(resource_path(None), None);
        assert_eq!(resource_path(Some("")), None);
        assert_eq!(resource_path(Some("http://example.invalid/x")), None);
        assert_eq!(resource_path(Some("file://otherhost/x")), None);
        assert_eq!(resource_path(Some("file:///bad%2")), None);
        assert_eq!(resource_path(Some("file:///bad%zz")), None);
    }
}
