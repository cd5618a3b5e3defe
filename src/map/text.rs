//! Text formats (map YAML, MovingAI maps and scenarios) refuse binary files with a message
//! that says what the file is instead, rather than an encoding error.

use super::MapError;

/// `bytes` as text, or [`MapError::NotText`] naming the first byte that is not UTF-8 or is a
/// control character other than tab, line feed and carriage return. `format` names what the
/// file should have been, e.g. `"MovingAI map (.map)"`.
pub(crate) fn require_text<'a>(
    bytes: &'a [u8],
    path: &str,
    format: &'static str,
) -> Result<&'a str, MapError> {
    let (text, end) = match std::str::from_utf8(bytes) {
        Ok(t) => (t, None),
        Err(e) => ("", Some(e.valid_up_to())),
    };
    let valid = &bytes[..end.unwrap_or(bytes.len())];
    let control = valid
        .iter()
        .position(|&b| b.is_ascii_control() && !matches!(b, b'\t' | b'\n' | b'\r'));
    let bad = control.or(end);
    match bad {
        None => Ok(text),
        Some(offset) => Err(MapError::NotText {
            path: path.to_string(),
            format,
            line: 1 + bytes[..offset].iter().filter(|&&b| b == b'\n').count(),
            offset,
            byte: bytes[offset],
            hint: sniff(bytes).map_or(String::new(), |h| format!("; {h}")),
        }),
    }
}

/// A piece of a file quoted in a message: in quotes, cut to 40 characters with `...` so a
/// long line cannot swamp the message.
pub(crate) fn quote(s: &str) -> String {
    const MAX: usize = 40;
    match s.char_indices().nth(MAX) {
        None => format!("{s:?}"),
        Some((cut, _)) => format!("{:?}...", &s[..cut]),
    }
}

/// What a binary file looks like, from its first bytes.
fn sniff(bytes: &[u8]) -> Option<&'static str> {
    match bytes {
        [b'P', b'5' | b'2', ..] | [0x89, b'P', b'N', b'G', ..] | [b'B', b'M', ..] => Some(
            "it looks like an image: load it by its own name (.pgm, .png, .bmp) or name it in a map YAML's `image:` key",
        ),
        [0x1f, 0x8b, ..] => Some("it looks gzip-compressed: decompress it first"),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_offsets_point_at_the_first_binary_byte() {
        let e =
            require_text(b"type octile\nhe\x00ight", "m.map", "MovingAI map (.map)").unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.map:2: not a MovingAI map (.map): byte 0x00 at offset 14 is not text"
        );
        assert!(require_text("a\tb\r\nc".as_bytes(), "m", "x").is_ok());
    }

    #[test]
    fn quotes_are_cut_to_forty_characters() {
        assert_eq!(quote("ab"), "\"ab\"");
        let long = "x".repeat(1000);
        assert_eq!(quote(&long), format!("{:?}...", "x".repeat(40)));
    }
}
