//! The dashboard: the static files of `web/`, embedded in the binary (so `cargo run` from any
//! directory serves them), with their content types and revalidation by ETag.

use axum::Router;
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::get;

use super::AppState;
use super::error::ApiError;

/// (path, content type, content) of every file of the page.
const FILES: [(&str, &str, &str); 5] = [
    (
        "index.html",
        "text/html; charset=utf-8",
        include_str!("../../web/index.html"),
    ),
    (
        "app.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/app.js"),
    ),
    (
        "arm3d.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/arm3d.js"),
    ),
    (
        "plot.js",
        "text/javascript; charset=utf-8",
        include_str!("../../web/plot.js"),
    ),
    (
        "style.css",
        "text/css; charset=utf-8",
        include_str!("../../web/style.css"),
    ),
];

/// A strong ETag of the content: FNV-1a, 64 bits.
fn etag(content: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in content.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("\"{h:016x}\"")
}

fn serve_file(name: &str, headers: &HeaderMap) -> Response {
    let Some(&(_, content_type, content)) = FILES.iter().find(|f| f.0 == name) else {
        return ApiError::NotFound(format!("no file {name:?}")).into_response();
    };
    let tag = etag(content);
    // The page changes with the server: browsers revalidate each time and get 304 when unchanged.
    let mut response = if headers
        .get(header::IF_NONE_MATCH)
        .and_then(|v| v.to_str().ok())
        == Some(tag.as_str())
    {
        StatusCode::NOT_MODIFIED.into_response()
    } else {
        content.into_response()
    };
    let h = response.headers_mut();
    h.insert(header::CONTENT_TYPE, HeaderValue::from_static(content_type));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    if let Ok(v) = HeaderValue::from_str(&tag) {
        h.insert(header::ETAG, v);
    }
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    response
}

async fn index(headers: HeaderMap) -> Response {
    serve_file("index.html", &headers)
}

/// The page's routes: `/` and each of its files (named, so that other paths stay 404).
pub fn router() -> Router<AppState> {
    FILES.iter().fold(
        Router::new().route("/", get(index)),
        |router, &(name, _, _)| {
            router.route(
                &format!("/{name}"),
                get(move |headers: HeaderMap| async move { serve_file(name, &headers) }),
            )
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn etags_differ_by_content() {
        assert_ne!(etag("a"), etag("b"));
        assert_eq!(etag("a"), etag("a"));
    }
}
