//! Unit tests of `urdf_text`.

use super::strip_textures_without_filename as strip;

#[test]
fn strips_only_textures_without_filename() {
    let cases = [
        ("<a><texture/></a>", "<a></a>"),
        ("<a><texture /></a>", "<a></a>"),
        ("<a><texture></texture></a>", "<a></a>"),
        (
            "<a><texture filename=\"x.png\"/></a>",
            "<a><texture filename=\"x.png\"/></a>",
        ),
        ("<a><textures/><texture/></a>", "<a><textures/></a>"),
        ("<a>no texture here</a>", "<a>no texture here</a>"),
        ("<a><texture", "<a><texture"),
    ];
    for (input, expected) in cases {
        assert_eq!(strip(input), expected, "input {input}");
    }
}
