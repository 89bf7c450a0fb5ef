//! Text-level repairs applied before urdf-rs parses a document.

/// Removes every `<texture>` element that has no `filename` attribute.
///
/// urdf-rs 0.10 rejects such elements ("missing field `filename`"), yet some official robot
/// models contain `<texture/>`. A texture never matters for kinematics. Both the self-closing form
/// and `<texture ...>...</texture>` are removed; textures with a filename are kept verbatim.
pub(crate) fn strip_textures_without_filename(xml: &str) -> std::borrow::Cow<'_, str> {
    if !xml.contains("<texture") {
        return std::borrow::Cow::Borrowed(xml);
    }
    let mut out = String::with_capacity(xml.len());
    let mut rest = xml;
    while let Some(start) = rest.find("<texture") {
        let after_name = &rest[start + "<texture".len()..];
        // Only a real element start: `<texture` followed by whitespace, `/` or `>`.
        let is_element = after_name
            .chars()
            .next()
            .is_some_and(|c| c.is_whitespace() || c == '/' || c == '>');
        let Some(tag_end) = after_name.find('>') else {
            break;
        };
        if !is_element {
            out.push_str(&rest[..start + "<texture".len()]);
            rest = after_name;
            continue;
        }
        let attributes = &after_name[..tag_end];
        let self_closing = attributes.trim_end().ends_with('/');
        let has_filename = attributes.contains("filename");
        let element_end = if self_closing {
            start + "<texture".len() + tag_end + 1
        } else if let Some(close) = after_name.find("</texture>") {
            start + "<texture".len() + close + "</texture>".len()
        } else {
            // Unclosed: leave it to the parser to report.
            break;
        };
        if has_filename {
            out.push_str(&rest[..element_end]);
        } else {
            out.push_str(&rest[..start]);
        }
        rest = &rest[element_end..];
    }
    out.push_str(rest);
    std::borrow::Cow::Owned(out)
}

#[cfg(test)]
mod tests;
