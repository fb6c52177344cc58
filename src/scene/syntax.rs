//! Parse errors as short messages. The parsers' own reports quote the whole offending line (a
//! 0.6 MB line is a 0.6 MB message) and may quote a value whole (`invalid type: string "…"`);
//! these keep the parser's words, cut to [`MAX_MESSAGE`] characters, and show at most
//! [`EXCERPT`] characters on each side of the column, with a caret under it.

/// The most characters of the parser's own message kept.
pub(crate) const MAX_MESSAGE: usize = 240;
/// Characters of the line shown on each side of the error's column.
pub(crate) const EXCERPT: usize = 40;

/// `text` cut to `max` characters, with `…` where it was cut.
pub(crate) fn shorten(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        Some((at, _)) => format!("{}…", &text[..at]),
        None => text.to_string(),
    }
}

/// A TOML parse error in `text`: where it is (line, column, an excerpt with a caret) and what.
pub(crate) fn toml_error(text: &str, error: &toml::de::Error) -> String {
    let what = shorten(error.message().trim_end(), MAX_MESSAGE);
    match error.span() {
        Some(span) => located("TOML", text, span.start.min(text.len()), &what),
        None => format!("TOML parse error: {what}"),
    }
}

/// A JSON parse error in `text`, as [`toml_error`] gives a TOML one.
pub(crate) fn json_error(text: &str, error: &serde_json::Error) -> String {
    // serde_json's message ends with " at line L column C", given again below.
    let message = error.to_string();
    let what = match message.rfind(" at line ") {
        Some(at) => &message[..at],
        None => &message,
    };
    let what = shorten(what, MAX_MESSAGE);
    if error.line() == 0 {
        return format!("JSON parse error: {what}");
    }
    let line_start = text
        .split_inclusive('\n')
        .take(error.line() - 1)
        .map(str::len)
        .sum::<usize>();
    let line = text[line_start.min(text.len())..]
        .lines()
        .next()
        .unwrap_or("");
    // The column counts bytes from 1 and points at (or just past) the offending character.
    let mut offset = line_start + error.column().saturating_sub(1).min(line.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    located("JSON", text, offset, &what)
}

/// `KIND parse error at line L, column C`, the excerpt around byte `offset` of `text` with a
/// caret, and `what`.
fn located(kind: &str, text: &str, offset: usize, what: &str) -> String {
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let line_number = text[..line_start].matches('\n').count() + 1;
    let before: Vec<char> = text[line_start..offset].chars().collect();
    let after: Vec<char> = text[offset..line_end]
        .trim_end_matches('\r')
        .chars()
        .collect();
    let column = before.len() + 1;
    let shown_before = &before[before.len().saturating_sub(EXCERPT)..];
    let cut_before = shown_before.len() < before.len();
    let shown_after = &after[..after.len().min(EXCERPT)];
    let cut_after = shown_after.len() < after.len();
    let excerpt = format!(
        "{}{}{}{}",
        if cut_before { "…" } else { "" },
        shown_before.iter().collect::<String>(),
        shown_after.iter().collect::<String>(),
        if cut_after { "…" } else { "" },
    );
    let caret = " ".repeat(shown_before.len() + usize::from(cut_before));
    let gutter = " ".repeat(line_number.to_string().len());
    format!(
        "{kind} parse error at line {line_number}, column {column}\n{gutter} |\n{line_number} | \
         {excerpt}\n{gutter} | {caret}^\n{what}"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_is_shown_around_the_column() {
        let text = format!("a = 1\neye = [{}@]\n", "1, ".repeat(200_000));
        let error = toml::from_str::<toml::Table>(&text).unwrap_err();
        let message = toml_error(&text, &error);
        assert!(message.len() < 400, "{} bytes: {message}", message.len());
        assert!(
            message.starts_with("TOML parse error at line 2, column 600008\n"),
            "{message}"
        );
        // The caret sits under the '@'.
        let lines: Vec<&str> = message.lines().collect();
        let at = lines[2].chars().position(|c| c == '@');
        assert_eq!(lines[3].chars().position(|c| c == '^'), at, "{message}");
    }

    #[test]
    fn short_lines_read_as_the_parser_wrote_them() {
        let text = "[camera]\nfov_y = \n";
        let error = toml::from_str::<toml::Table>(text).unwrap_err();
        let message = toml_error(text, &error);
        assert!(
            message.starts_with("TOML parse error at line 2, column 9\n"),
            "{message}"
        );
        assert!(message.contains("2 | fov_y = \n  |         ^"), "{message}");
        let json = format!("{{\"a\": \"{}\" x}}", "é".repeat(100_000));
        let error = serde_json::from_str::<serde_json::Value>(&json).unwrap_err();
        let message = json_error(&json, &error);
        assert!(message.len() < 400, "{message}");
        assert!(
            message.starts_with("JSON parse error at line 1, column "),
            "{message}"
        );
        assert_eq!(shorten("abcdef", 3), "abc…");
        assert_eq!(shorten("abc", 3), "abc");
    }
}
