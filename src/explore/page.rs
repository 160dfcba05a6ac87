//! The page, its script and its styles (`assets/explore/`), carried in the binary: the server
//! serves them as they are; a snapshot inlines them into one file with its data.

use super::http::Response;

/// The page.
pub const INDEX_HTML: &str = include_str!("../../assets/explore/index.html");
/// Its script (plain JavaScript, no module, no library): the heatmap's and the 3-D view's
/// factories, then the page that calls them, served as one `/explore.js`.
pub const SCRIPT_JS: &str = concat!(
    include_str!("../../assets/explore/map-view.js"),
    include_str!("../../assets/explore/arm-view.js"),
    include_str!("../../assets/explore/explore.js"),
);
/// Its styles.
pub const STYLES_CSS: &str = include_str!("../../assets/explore/explore.css");

/// What the page may load when served: its own script, styles and API, pictures it makes
/// itself; nothing from elsewhere. Only a page served from this machine (a notebook's) may hold
/// it in a frame. (CSP's host sources have no form for an IPv6 literal: Chromium rejects
/// `http://[::1]:*` with an error in the console, so a notebook served on `[::1]` cannot frame
/// the page; one on `localhost` or `127.0.0.1` can.)
const POLICY: &str = "default-src 'none'; script-src 'self'; style-src 'self'; \
                      connect-src 'self'; img-src 'self' data: blob:; \
                      frame-ancestors 'self' http://localhost:* http://127.0.0.1:*; \
                      base-uri 'none'; form-action 'none'";

/// `GET /`.
pub fn index() -> Response {
    Response::new(
        200,
        "text/html; charset=utf-8",
        INDEX_HTML.as_bytes().to_vec(),
    )
    .with_header("Content-Security-Policy", POLICY)
    .with_header("Referrer-Policy", "no-referrer")
}

/// `GET /explore.js`.
pub fn script() -> Response {
    Response::new(
        200,
        "text/javascript; charset=utf-8",
        SCRIPT_JS.as_bytes().to_vec(),
    )
}

/// `GET /explore.css`.
pub fn styles() -> Response {
    Response::new(
        200,
        "text/css; charset=utf-8",
        STYLES_CSS.as_bytes().to_vec(),
    )
}

/// The page as one file: styles and script inlined, and `data` (JSON) in a
/// `<script type="application/json" id="drmap-snapshot">` the script reads instead of asking a
/// server.
pub fn inline(data: &str) -> String {
    // `</` inside a script element would end it: JSON may write it `<\/`.
    let data = data.replace("</", "<\\/");
    let script = SCRIPT_JS.replace("</script", "<\\/script");
    INDEX_HTML
        .replace(
            r#"<link rel="stylesheet" href="explore.css">"#,
            &format!("<style>\n{STYLES_CSS}</style>"),
        )
        .replace(
            r#"<script src="explore.js"></script>"#,
            &format!(
                "<script type=\"application/json\" id=\"drmap-snapshot\">{data}</script>\n\
                 <script>\n{script}</script>"
            ),
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_names_its_files_and_inlining_replaces_them() {
        assert!(INDEX_HTML.contains(r#"<link rel="stylesheet" href="explore.css">"#));
        assert!(INDEX_HTML.contains(r#"<script src="explore.js"></script>"#));
        let one = inline(r#"{"a": "</script>"}"#);
        assert!(!one.contains("href=\"explore.css\"") && !one.contains("src=\"explore.js\""));
        assert!(one.contains(r#"{"a": "<\/script>"}"#));
        // nothing is fetched from elsewhere
        for text in [INDEX_HTML, SCRIPT_JS, STYLES_CSS] {
            assert!(!text.contains("http://") && !text.contains("https://"));
        }
        // the page loads from its own origin only; frames of loopback pages alone may hold it
        assert!(POLICY.starts_with("default-src 'none'; script-src 'self'; style-src 'self'"));
        let ancestors = POLICY
            .split(';')
            .find_map(|d| d.trim().strip_prefix("frame-ancestors "))
            .unwrap();
        for source in ancestors.split_whitespace() {
            assert!(
                source == "'self'"
                    || ["http://localhost:", "http://127.0.0.1:"]
                        .iter()
                        .any(|p| source.starts_with(p)),
                "{source}"
            );
        }
    }
}
