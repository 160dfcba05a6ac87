//! The little HTTP/1.1 server under `drmap explore`, on `std::net` alone (docs/explore.md#choices-and-why
//! says why no crate): a thread accepts connections, a thread per connection reads one request
//! (head at most [`MAX_HEAD`] bytes, a `Content-Length` body at most [`MAX_BODY`]) and hands it
//! to the one thread that computes ([`serve`]), which writes the answer on the connection itself
//! (one hand-off between threads fewer on the way back: on a loaded machine each costs a wait for
//! a core) and tells the connection's thread, which then closes it (`Connection: close`: one
//! request per connection). A client that does not read its answer holds the computing thread
//! for at most `CLIENT_TIMEOUT`. Whatever a client sends — a
//! malformed head, a body too long, nothing at all — ends with an answer or a closed socket in
//! that client's own thread, and the server goes on serving.

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// The most bytes of a request's line and headers.
pub const MAX_HEAD: usize = 16 * 1024;
/// The most bytes of a request's body (64 KiB).
pub const MAX_BODY: usize = 64 * 1024;
/// Connections open at once beyond which new ones are closed at once.
const MAX_CONNECTIONS: usize = 64;
/// How long a client may take to send its request, or to take the answer.
const CLIENT_TIMEOUT: Duration = Duration::from_secs(10);

/// A request as read: method, path and query of the target, headers, body.
#[derive(Debug, Clone, PartialEq)]
pub struct Request {
    /// `GET`, `POST`, …
    pub method: String,
    /// The target's path (`/api/map`), as sent.
    pub path: String,
    /// The target's query, after `?` (empty where there is none).
    pub query: String,
    /// The headers, names in lower case, in order.
    pub headers: Vec<(String, String)>,
    /// The body.
    pub body: Vec<u8>,
}

impl Request {
    /// The value of header `name` (lower case), the first if repeated.
    pub fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }
}

/// An answer: status, content type, extra headers, body.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// The status code.
    pub status: u16,
    /// `Content-Type`.
    pub content_type: String,
    /// Further headers (ASCII only).
    pub headers: Vec<(String, String)>,
    /// The body.
    pub body: Vec<u8>,
}

impl Response {
    /// An answer of `status` with `body` of `content_type`.
    pub fn new(status: u16, content_type: &str, body: Vec<u8>) -> Response {
        Response {
            status,
            content_type: content_type.into(),
            headers: Vec::new(),
            body,
        }
    }

    /// `{"error": message}` with `status`.
    pub fn error(status: u16, message: &str) -> Response {
        let body = serde_json::to_vec(&serde_json::json!({ "error": message }))
            .expect("a string serialises");
        Response::new(status, "application/json", body)
    }

    /// Adds a header.
    pub fn with_header(mut self, name: &str, value: &str) -> Response {
        self.headers.push((name.into(), value.into()));
        self
    }

    /// The head on the wire: status line, headers, the blank line.
    fn head(&self) -> String {
        let mut head = format!(
            "HTTP/1.1 {} {}\r\nContent-Type: {}\r\nContent-Length: {}\r\nConnection: close\r\n\
             Cache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n",
            self.status,
            reason(self.status),
            self.content_type,
            self.body.len()
        );
        for (name, value) in &self.headers {
            head.push_str(&format!("{name}: {value}\r\n"));
        }
        head.push_str("\r\n");
        head
    }

    /// The bytes on the wire: the head, then the body.
    #[cfg(test)]
    fn to_bytes(&self) -> Vec<u8> {
        let mut bytes = self.head().into_bytes();
        bytes.extend_from_slice(&self.body);
        bytes
    }
}

/// The reason phrase of a status code.
fn reason(status: u16) -> &'static str {
    match status {
        200 => "OK",
        400 => "Bad Request",
        403 => "Forbidden",
        404 => "Not Found",
        405 => "Method Not Allowed",
        408 => "Request Timeout",
        411 => "Length Required",
        413 => "Content Too Large",
        431 => "Request Header Fields Too Large",
        500 => "Internal Server Error",
        503 => "Service Unavailable",
        505 => "HTTP Version Not Supported",
        _ => "",
    }
}

/// A request handed to the computing thread, with the connection its answer is written on and
/// the channel that tells the connection's thread it has been.
type Job = (Request, TcpStream, mpsc::Sender<()>);

/// Serves `listener` until `stop()` says so (it is asked at least every 100 ms): every request
/// is answered by `handle`, on the calling thread, one at a time. Returns once the acceptor has
/// stopped; connections still open then are left to close on their own.
pub fn serve(
    listener: TcpListener,
    handle: &mut dyn FnMut(&Request) -> Response,
    stop: &dyn Fn() -> bool,
) -> std::io::Result<()> {
    let addr = listener.local_addr()?;
    let (send, receive) = mpsc::channel::<Job>();
    let done = Arc::new(AtomicBool::new(false));
    let acceptor = {
        let done = done.clone();
        std::thread::Builder::new()
            .name("explore-accept".into())
            .spawn(move || accept(listener, send, &done))?
    };
    while !stop() {
        match receive.recv_timeout(Duration::from_millis(100)) {
            Ok((request, mut stream, written)) => {
                write_answer(&mut stream, &handle(&request));
                // The client's thread may have gone: then nobody closes but the drop.
                let _ = written.send(());
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {}
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        }
    }
    done.store(true, Ordering::SeqCst);
    // Wakes the acceptor from accept(), so that it sees `done` and drops the listener.
    let _ = TcpStream::connect_timeout(&wake_address(addr), Duration::from_millis(200));
    let _ = acceptor.join();
    Ok(())
}

/// Where to connect to reach a listener bound to `addr` (the unspecified address is reached by
/// the loopback one).
fn wake_address(addr: SocketAddr) -> SocketAddr {
    let mut to = addr;
    if to.ip().is_unspecified() {
        to.set_ip(match addr {
            SocketAddr::V4(_) => std::net::Ipv4Addr::LOCALHOST.into(),
            SocketAddr::V6(_) => std::net::Ipv6Addr::LOCALHOST.into(),
        });
    }
    to
}

/// The acceptor: one thread per connection, at most [`MAX_CONNECTIONS`] at once.
fn accept(listener: TcpListener, send: mpsc::Sender<Job>, done: &AtomicBool) {
    let open = Arc::new(AtomicUsize::new(0));
    for stream in listener.incoming() {
        if done.load(Ordering::SeqCst) {
            break;
        }
        let Ok(stream) = stream else { continue };
        if open.fetch_add(1, Ordering::SeqCst) >= MAX_CONNECTIONS {
            open.fetch_sub(1, Ordering::SeqCst);
            continue; // dropped: closed
        }
        let (send, open) = (send.clone(), open.clone());
        let spawned = std::thread::Builder::new()
            .name("explore-client".into())
            .spawn(move || {
                connection(stream, &send);
                open.fetch_sub(1, Ordering::SeqCst);
            });
        if spawned.is_err() {
            // No thread to be had: the connection was dropped with the closure.
        }
    }
}

/// One connection: reads its request and has the computing thread answer it (or answers a
/// malformed one itself), then closes.
fn connection(mut stream: TcpStream, send: &mpsc::Sender<Job>) {
    let _ = stream.set_read_timeout(Some(CLIENT_TIMEOUT));
    let _ = stream.set_write_timeout(Some(CLIENT_TIMEOUT));
    let _ = stream.set_nodelay(true);
    match read_request(&mut stream) {
        Ok(None) => return, // closed before a request: a browser's spare connection
        Ok(Some(request)) => {
            let Ok(writer) = stream.try_clone() else {
                return; // no descriptor to be had: closed
            };
            let (written, wait) = mpsc::channel();
            if send.send((request, writer, written)).is_err() || wait.recv().is_err() {
                return; // the server is stopping
            }
        }
        Err(response) => write_answer(&mut stream, &response),
    }
    // What the client still sends (the rest of a body too long) is read and dropped for a
    // moment, so that closing does not reset the connection before it has read the answer.
    let _ = stream.set_read_timeout(Some(Duration::from_millis(500)));
    let mut sink = [0u8; 8192];
    let mut left = 4 * MAX_BODY;
    while left > 0 {
        match stream.read(&mut sink) {
            Ok(0) | Err(_) => break,
            Ok(k) => left = left.saturating_sub(k),
        }
    }
}

/// Writes `response` and ends the connection's sending half (a client that has gone makes
/// both fail, which is no one's concern but its own).
fn write_answer(stream: &mut TcpStream, response: &Response) {
    // Head and body in two writes: a map's body is not copied behind its head.
    let _ = stream
        .write_all(response.head().as_bytes())
        .and_then(|()| stream.write_all(&response.body));
    let _ = stream.flush();
    let _ = stream.shutdown(Shutdown::Write);
}

/// Reads one request: `Ok(None)` where the client closed before sending anything, `Err` with
/// the answer where it sent something that is not a request this server takes.
fn read_request(stream: &mut TcpStream) -> Result<Option<Request>, Response> {
    let mut buf = Vec::with_capacity(1024);
    let mut chunk = [0u8; 4096];
    let head_end = loop {
        if let Some(k) = find(&buf, b"\r\n\r\n") {
            break k;
        }
        if buf.len() > MAX_HEAD {
            return Err(Response::error(
                431,
                &format!("the request's head is longer than {MAX_HEAD} bytes"),
            ));
        }
        match stream.read(&mut chunk) {
            Ok(0) if buf.is_empty() => return Ok(None),
            Ok(0) => return Err(Response::error(400, "the request ended inside its head")),
            Ok(k) => buf.extend_from_slice(&chunk[..k]),
            Err(_) if buf.is_empty() => return Ok(None),
            Err(_) => return Err(Response::error(408, "the request did not arrive in time")),
        }
    };
    let head = std::str::from_utf8(&buf[..head_end])
        .map_err(|_| Response::error(400, "the request's head is not UTF-8"))?;
    let mut request = parse_head(head)?;
    if request.header("transfer-encoding").is_some() {
        return Err(Response::error(
            411,
            "request bodies must come with a Content-Length (no Transfer-Encoding)",
        ));
    }
    if request
        .headers
        .iter()
        .filter(|(n, _)| n == "content-length")
        .count()
        > 1
    {
        return Err(Response::error(400, "more than one Content-Length header"));
    }
    let length = match request.header("content-length") {
        None => 0,
        Some(text) => text.trim().parse::<u64>().map_err(|_| {
            Response::error(400, &format!("Content-Length '{text}' is not a number"))
        })?,
    };
    if length > MAX_BODY as u64 {
        return Err(Response::error(
            413,
            &format!("the request's body has {length} bytes, more than {MAX_BODY} (64 KiB)"),
        ));
    }
    let mut body = buf[head_end + 4..].to_vec();
    let length = length as usize;
    if body.len() > length {
        return Err(Response::error(
            400,
            "more bytes than the Content-Length (one request per connection)",
        ));
    }
    while body.len() < length {
        let want = (length - body.len()).min(chunk.len());
        match stream.read(&mut chunk[..want]) {
            Ok(0) => {
                return Err(Response::error(
                    400,
                    "the body ended before its Content-Length",
                ));
            }
            Ok(k) => body.extend_from_slice(&chunk[..k]),
            Err(_) => return Err(Response::error(408, "the body did not arrive in time")),
        }
    }
    request.body = body;
    Ok(Some(request))
}

/// The request line and headers.
fn parse_head(head: &str) -> Result<Request, Response> {
    let mut lines = head.split("\r\n");
    let line = lines.next().unwrap_or_default();
    let bad = || {
        Response::error(
            400,
            &format!("malformed request line '{}'", line.escape_debug()),
        )
    };
    let mut parts = line.split(' ');
    let (Some(method), Some(target), Some(version), None) =
        (parts.next(), parts.next(), parts.next(), parts.next())
    else {
        return Err(bad());
    };
    if !version.starts_with("HTTP/1.") {
        return Err(Response::error(
            505,
            &format!("{version} is not spoken here (HTTP/1.1)"),
        ));
    }
    if method.is_empty() || !method.bytes().all(|b| b.is_ascii_uppercase()) {
        return Err(bad());
    }
    // Only the origin form `/path?query`: an absolute URL or `*` names nothing here.
    if !target.starts_with('/') {
        return Err(bad());
    }
    let (path, query) = target.split_once('?').unwrap_or((target, ""));
    let mut headers = Vec::new();
    for line in lines {
        let (name, value) = line.split_once(':').ok_or_else(|| {
            Response::error(
                400,
                &format!("malformed header line '{}'", line.escape_debug()),
            )
        })?;
        if name.is_empty() || name.contains(char::is_whitespace) {
            return Err(Response::error(
                400,
                &format!("malformed header name '{name}'"),
            ));
        }
        headers.push((name.to_ascii_lowercase(), value.trim().to_string()));
    }
    Ok(Request {
        method: method.into(),
        path: path.into(),
        query: query.into(),
        headers,
        body: Vec::new(),
    })
}

/// Where `needle` first occurs in `hay`.
fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heads_parse_and_malformed_ones_are_answered() {
        let r =
            parse_head("POST /api/map?x=1 HTTP/1.1\r\nHost: 127.0.0.1:8150\r\nContent-Length: 3")
                .unwrap();
        assert_eq!(
            (r.method.as_str(), r.path.as_str(), r.query.as_str()),
            ("POST", "/api/map", "x=1")
        );
        assert_eq!(r.header("host"), Some("127.0.0.1:8150"));
        for (head, status) in [
            ("GET / HTTP/2", 505),
            ("GET http://evil/ HTTP/1.1", 400),
            ("get / HTTP/1.1", 400),
            ("GET /  HTTP/1.1", 400),
            ("GET / HTTP/1.1\r\nno colon", 400),
        ] {
            assert_eq!(parse_head(head).unwrap_err().status, status, "{head}");
        }
    }

    #[test]
    fn answers_carry_their_length_and_close() {
        let bytes = Response::error(413, "too big")
            .with_header("X-A", "b")
            .to_bytes();
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.starts_with("HTTP/1.1 413 Content Too Large\r\n"),
            "{text}"
        );
        assert!(text.contains("Connection: close\r\n") && text.contains("X-A: b\r\n"));
        assert!(text.ends_with("\r\n\r\n{\"error\":\"too big\"}"), "{text}");
        assert!(!text.to_ascii_lowercase().contains("access-control"));
    }
}
