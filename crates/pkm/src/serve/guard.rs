//! Who may talk to the server, and what every answer carries.
//!
//! A lab PC runs other programs and opens other web pages, and any of them can send requests to
//! a port on 127.0.0.1. So, as Jupyter's server does:
//! - every `/api/` request needs the launch token: `Authorization: Bearer <token>` (scripts) or
//!   the `pkm_token` cookie that opening the printed link sets (HttpOnly, SameSite=Strict);
//! - the `Host` header must name this server (`127.0.0.1`, `localhost`, `[::1]` or `--host`,
//!   with its port): a DNS-rebinding page (`Host: evil.example`) is refused;
//! - an `Origin` other than the server's own is refused, and bodies must be
//!   `application/json`, so no cross-origin request is a CORS "simple" one;
//! - every answer has a Content-Security-Policy (scripts only from the page, no framing),
//!   `nosniff`, `no-referrer` and `no-store`; every error is JSON `{field, value, reason}`.

use axum::body::Body;
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};
use pkm_core::error::RequestError;
use std::sync::Arc;

/// The cookie the page's requests carry the token in.
pub const COOKIE: &str = "pkm_token";

/// The policy every response carries: scripts from the page only, no framing, requests to this
/// server only.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; style-src \
     'self' 'unsafe-inline'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; \
     form-action 'none'; frame-ancestors 'none'";

/// What the guard checks requests against.
#[derive(Debug, Clone)]
pub struct Guard {
    token: String,
    /// Accepted `Host` values (with the port).
    hosts: Vec<String>,
}

impl Guard {
    /// A guard for a server listening on `port` (`bound`: the `--host` address) with `token`.
    pub fn new(token: String, bound: std::net::IpAddr, port: u16) -> Guard {
        let mut names = vec![
            "127.0.0.1".to_string(),
            "localhost".to_string(),
            "[::1]".to_string(),
        ];
        let own = match bound {
            std::net::IpAddr::V6(v6) => format!("[{v6}]"),
            v4 => v4.to_string(),
        };
        if !names.contains(&own) && !bound.is_unspecified() {
            names.push(own);
        }
        let mut hosts: Vec<String> = names.iter().map(|n| format!("{n}:{port}")).collect();
        if port == 80 {
            hosts.extend(names);
        }
        Guard { token, hosts }
    }

    fn host_ok(&self, headers: &HeaderMap) -> bool {
        headers
            .get(header::HOST)
            .and_then(|h| h.to_str().ok())
            .is_some_and(|h| self.hosts.iter().any(|a| a.eq_ignore_ascii_case(h)))
    }

    fn origin_ok(&self, headers: &HeaderMap) -> bool {
        match headers.get(header::ORIGIN) {
            None => true,
            Some(o) => o.to_str().ok().is_some_and(|o| {
                self.hosts
                    .iter()
                    .any(|h| o.eq_ignore_ascii_case(&format!("http://{h}")))
            }),
        }
    }

    /// The token a request presents: its bearer token, else its cookie.
    fn presented(headers: &HeaderMap) -> Option<String> {
        if let Some(v) = headers
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
        {
            return Some(v.strip_prefix("Bearer ").unwrap_or("").trim().to_string());
        }
        headers
            .get_all(header::COOKIE)
            .iter()
            .filter_map(|v| v.to_str().ok())
            .flat_map(|v| v.split(';'))
            .find_map(|c| {
                let (k, v) = c.trim().split_once('=')?;
                (k == COOKIE).then(|| v.to_string())
            })
    }

    /// True when `given` is the token (compared in constant time).
    pub fn matches(&self, given: &str) -> bool {
        let (a, b) = (self.token.as_bytes(), given.as_bytes());
        a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
    }

    fn authenticated(&self, headers: &HeaderMap) -> Option<bool> {
        Guard::presented(headers).map(|t| self.matches(&t))
    }
}

/// A JSON error answer ([`super::error::ApiError`]).
pub fn error(status: StatusCode, field: &str, value: &str, reason: impl Into<String>) -> Response {
    super::error::ApiError::new(status, field, value, reason).into_response()
}

/// The page's answer to a browser without the token: how to get in (no script, no data).
const LOCKED_PAGE: &str = "<!doctype html><meta charset=utf-8><title>pkm serve</title>\
<p>This designer needs the link <code>pkm serve</code> printed when it started \
(<code>http://…/?token=…</code>): open that link.</p>";

/// A header's text as the client sent it (empty when absent or not text), for an error's value.
fn text_of(headers: &HeaderMap, name: header::HeaderName) -> String {
    headers
        .get(name)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("")
        .to_string()
}

fn is_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .is_some_and(|m| m.trim().eq_ignore_ascii_case("application/json"))
}

/// The guard as a layer: refuses what may not pass, answers the launch link, then adds the
/// headers every answer carries and turns any non-JSON error into JSON.
pub async fn layer(State(guard): State<Arc<Guard>>, request: Request, next: Next) -> Response {
    let mut response = check(&guard, request, next).await;
    let h = response.headers_mut();
    for (name, value) in [
        (header::CONTENT_SECURITY_POLICY, CONTENT_SECURITY_POLICY),
        (header::X_CONTENT_TYPE_OPTIONS, "nosniff"),
        (header::X_FRAME_OPTIONS, "DENY"),
        (header::REFERRER_POLICY, "no-referrer"),
        (header::CACHE_CONTROL, "no-store"),
    ] {
        h.insert(name, HeaderValue::from_static(value));
    }
    json_errors(response).await
}

async fn check(guard: &Guard, request: Request, next: Next) -> Response {
    let headers = request.headers();
    if !guard.host_ok(headers) {
        return error(
            StatusCode::FORBIDDEN,
            "Host",
            &text_of(headers, header::HOST),
            "this server answers only requests addressed to itself (127.0.0.1, localhost, \
             [::1] or its --host, with its port)",
        );
    }
    if !guard.origin_ok(headers) {
        return error(
            StatusCode::FORBIDDEN,
            "Origin",
            &text_of(headers, header::ORIGIN),
            "a page of another origin may not use this server",
        );
    }
    let path = request.uri().path().to_string();
    if path == "/" && request.method() == Method::GET {
        // The launch link: trade its token for the cookie, and drop it from the address bar.
        let query_token = request.uri().query().and_then(|q| {
            q.split('&')
                .find_map(|kv| kv.strip_prefix("token="))
                .map(str::to_string)
        });
        if let Some(t) = query_token {
            if !guard.matches(&t) {
                return locked(StatusCode::FORBIDDEN);
            }
            let cookie = format!("{COOKIE}={t}; HttpOnly; SameSite=Strict; Path=/");
            // The page's state in the link stays; the token goes.
            let kept: Vec<&str> = request
                .uri()
                .query()
                .unwrap_or("")
                .split('&')
                .filter(|kv| !kv.is_empty() && !kv.starts_with("token="))
                .collect();
            let location = if kept.is_empty() {
                "/".to_string()
            } else {
                format!("/?{}", kept.join("&"))
            };
            let location =
                HeaderValue::from_str(&location).unwrap_or(HeaderValue::from_static("/"));
            let mut r = (StatusCode::SEE_OTHER, [(header::LOCATION, location)]).into_response();
            if let Ok(v) = HeaderValue::from_str(&cookie) {
                r.headers_mut().insert(header::SET_COOKIE, v);
            }
            return r;
        }
        if guard.authenticated(headers) != Some(true) {
            return locked(StatusCode::UNAUTHORIZED);
        }
    }
    if path.starts_with("/api/") {
        match guard.authenticated(headers) {
            None => {
                return error(
                    StatusCode::UNAUTHORIZED,
                    "token",
                    "",
                    "send the launch token (Authorization: Bearer <token>, or open the link \
                     pkm serve printed)",
                )
            }
            Some(false) => {
                return error(
                    StatusCode::FORBIDDEN,
                    "token",
                    "",
                    "the token is not this server's",
                )
            }
            Some(true) => {}
        }
        if request.method() == Method::POST && !is_json(headers) {
            return error(
                StatusCode::UNSUPPORTED_MEDIA_TYPE,
                "Content-Type",
                &text_of(headers, header::CONTENT_TYPE),
                "a request body is JSON: send Content-Type: application/json",
            );
        }
    }
    next.run(request).await
}

fn locked(status: StatusCode) -> Response {
    (
        status,
        [(header::CONTENT_TYPE, "text/html; charset=utf-8")],
        LOCKED_PAGE,
    )
        .into_response()
}

/// An error answer that is not JSON yet (the router's own 404/405, an extractor's 400, a body
/// limit's 413) becomes `{field, value, reason}`.
async fn json_errors(response: Response) -> Response {
    let status = response.status();
    let is_error = status.is_client_error() || status.is_server_error();
    let json = response
        .headers()
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.starts_with("application/json") || v.starts_with("text/html"));
    if !is_error || json {
        return response;
    }
    let (mut parts, body) = response.into_parts();
    let text = axum::body::to_bytes(body, 64 * 1024)
        .await
        .map(|b| String::from_utf8_lossy(&b).trim().to_string())
        .unwrap_or_default();
    let field = match status {
        StatusCode::NOT_FOUND => "route",
        StatusCode::METHOD_NOT_ALLOWED => "method",
        StatusCode::PAYLOAD_TOO_LARGE => "body",
        _ => "request",
    };
    let reason = if text.is_empty() {
        status.canonical_reason().unwrap_or("refused").to_string()
    } else {
        text
    };
    let body = serde_json::to_vec(&RequestError::new(field, "", reason)).unwrap_or_default();
    parts.headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static("application/json"),
    );
    parts.headers.remove(header::CONTENT_LENGTH);
    Response::from_parts(parts, Body::from(body))
}
