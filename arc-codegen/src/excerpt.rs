//! Quoting user text in messages: a cell, a name or a header may be a megabyte
//! long, and an error that echoes it whole buries what it says.

/// At most this many characters of a text are quoted.
pub const MAX_QUOTED: usize = 40;

/// `text` for a message: whole when short, else its first [`MAX_QUOTED`]
/// characters, `…` and its length (`999999…` becomes `9999…(60001 bytes)`).
pub fn excerpt(text: &str) -> String {
    match text.char_indices().nth(MAX_QUOTED) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… ({} bytes)", &text[..cut], text.len()),
    }
}

/// `message` with every `` `quoted` `` part longer than [`MAX_QUOTED`]
/// characters cut to its [`excerpt`] (for messages of other crates, such as
/// the TOML parser's "unknown field `…`").
pub fn shorten_quoted(message: &str) -> String {
    let parts: Vec<&str> = message.split('`').collect();
    if parts.len() < 3 {
        return message.to_string();
    }
    parts
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if i % 2 == 1 && i + 1 < parts.len() {
                excerpt(p)
            } else {
                (*p).to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_texts_are_cut_at_a_character() {
        assert_eq!(excerpt("abc"), "abc");
        let long = "é".repeat(50);
        assert_eq!(excerpt(&long), format!("{}… (100 bytes)", "é".repeat(40)));
        let message = format!("unknown field `{}`, expected `plant`", "k".repeat(41));
        assert_eq!(
            shorten_quoted(&message),
            format!(
                "unknown field `{}… (41 bytes)`, expected `plant`",
                "k".repeat(40)
            )
        );
    }
}
