//! `drmap explore`'s API through the real server on a free loopback port (docs/explore.md): the
//! map's bytes are `drmap map`'s NPY file, the picture its `--png`, the evaluation `drmap eval`'s
//! row; every bad request gets its status and the CLI's message, and the server goes on
//! serving; a foreign Host or Origin is refused; Ctrl-C ends it with 130 and leaves nothing.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A server started for one test, stopped (SIGINT) when dropped.
struct Server {
    child: Child,
    /// `127.0.0.1:PORT`.
    addr: String,
    _dir: tempfile::TempDir,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let dir = tempfile::tempdir().unwrap();
        let mut child = Command::new(env!("CARGO_BIN_EXE_drmap"))
            .current_dir(dir.path())
            .env("XDG_RUNTIME_DIR", std::env::temp_dir())
            .args(["explore", "--port", "0", "--backend", "cpu"])
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        let addr = first
            .trim()
            .strip_prefix("http://")
            .and_then(|s| s.strip_suffix('/'))
            .unwrap_or_else(|| panic!("the first line is the URL, got {first:?}"))
            .to_string();
        Server {
            child,
            addr,
            _dir: dir,
        }
    }

    /// One request with `host` as its Host header and extra header lines.
    fn raw(&self, method: &str, path: &str, host: &str, extra: &str, body: &[u8]) -> Answer {
        let mut s = TcpStream::connect(&self.addr).unwrap();
        s.set_read_timeout(Some(Duration::from_secs(120))).unwrap();
        let head = format!(
            "{method} {path} HTTP/1.1\r\nHost: {host}\r\nContent-Length: {}\r\n{extra}\r\n",
            body.len()
        );
        s.write_all(head.as_bytes()).unwrap();
        // a peer may answer (413) and close before it has read everything
        let _ = s.write_all(body);
        let mut bytes = Vec::new();
        s.read_to_end(&mut bytes).unwrap();
        Answer::parse(&bytes)
    }

    fn request(&self, method: &str, path: &str, body: &[u8]) -> Answer {
        self.raw(method, path, &self.addr, "", body)
    }

    fn post(&self, path: &str, json: &serde_json::Value) -> Answer {
        self.request("POST", path, json.to_string().as_bytes())
    }

    /// The server still answers.
    fn alive(&self) {
        let a = self.request("GET", "/api/arm", b"");
        assert_eq!(a.status, 200, "{}", a.text());
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = Command::new("kill")
            .arg("-INT")
            .arg(self.child.id().to_string())
            .status();
        let _ = self.child.wait();
    }
}

/// An answer: status, headers (names in lower case), body.
struct Answer {
    status: u16,
    headers: Vec<(String, String)>,
    body: Vec<u8>,
}

impl Answer {
    fn parse(bytes: &[u8]) -> Answer {
        let end = bytes
            .windows(4)
            .position(|w| w == b"\r\n\r\n")
            .expect("a head");
        let head = std::str::from_utf8(&bytes[..end]).unwrap();
        let mut lines = head.split("\r\n");
        let status = lines
            .next()
            .unwrap()
            .split(' ')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        let headers = lines
            .map(|l| {
                let (n, v) = l.split_once(':').unwrap();
                (n.to_ascii_lowercase(), v.trim().to_string())
            })
            .collect();
        Answer {
            status,
            headers,
            body: bytes[end + 4..].to_vec(),
        }
    }

    fn header(&self, name: &str) -> Option<&str> {
        self.headers
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }

    fn error(&self) -> String {
        let v: serde_json::Value = serde_json::from_slice(&self.body)
            .unwrap_or_else(|_| panic!("a JSON error, got {:?}", self.text()));
        v["error"].as_str().expect("an error message").to_string()
    }
}

/// Runs `drmap ARGS` in `dir` and returns stdout (failing the test unless it succeeds).
fn drmap(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_drmap"))
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", std::env::temp_dir())
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "drmap {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The one `Error: …` line of a failing `drmap ARGS`.
fn drmap_error(dir: &Path, args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_drmap"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "drmap {args:?} must fail");
    let stderr = String::from_utf8(out.stderr).unwrap();
    stderr
        .lines()
        .find_map(|l| l.strip_prefix("Error: "))
        .unwrap_or_else(|| panic!("no error line in {stderr}"))
        .to_string()
}

/// `drmap map`'s arguments for a job of the API.
fn map_args<'a>(arm: &'a [&'a str], job: &'a serde_json::Value, out: &'a str) -> Vec<String> {
    let mut args: Vec<String> = ["map"].iter().chain(arm).map(|s| s.to_string()).collect();
    for a in job["axes"].as_array().unwrap() {
        args.push(format!("--axis={}", a.as_str().unwrap()));
    }
    for s in job["set"].as_array().unwrap() {
        args.push(format!("--set={}", s.as_str().unwrap()));
    }
    args.push(format!("--index={}", job["index"].as_str().unwrap()));
    if let Some(l) = job["link"].as_u64() {
        args.push(format!("--link={l}"));
    }
    args.extend(["--backend", "cpu", "--out", out].map(String::from));
    if let Some(p) = job["precision"].as_str() {
        args.push(format!("--precision={p}"));
    }
    args
}

#[test]
fn maps_are_drmap_maps_npy_and_png_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    for (arm, job) in [
        (
            vec!["--preset", "paper"],
            serde_json::json!({"axes": ["q2=1:179:37", "q4=-30:150:29"],
                "set": ["q1=-q2/2", "q3=-(q2+q4)/2"], "index": "drmm", "link": 2}),
        ),
        (
            vec!["--preset", "panda"],
            serde_json::json!({"axes": ["q2=-90:90:24", "q4=-170:-10:20"],
                "set": ["q1=0", "q3=0", "q5=0", "q6=90", "q7=45"], "index": "drmm", "link": 3,
                "precision": "f64"}),
        ),
        (
            vec!["--preset", "panda"],
            serde_json::json!({"axes": ["q1=-90:90:16", "q2=-90:90:12"],
                "set": ["q4=-90", "q6=90"], "index": "drmsi"}),
        ),
    ] {
        let server = Server::start(&arm);
        let a = server.post("/api/map", &job);
        assert_eq!(a.status, 200, "{}", a.text());
        assert_eq!(a.header("content-type"), Some("application/octet-stream"));
        let seconds: f64 = a
            .header("x-drmap-compute-seconds")
            .unwrap()
            .parse()
            .unwrap();
        assert!(seconds > 0.0 && seconds < 60.0);
        let summary: serde_json::Value =
            serde_json::from_str(a.header("x-drmap-map").unwrap()).unwrap();
        let out = dir.path().join("m");
        let args = map_args(&arm, &job, out.to_str().unwrap());
        let mut png_args = args.clone();
        png_args.push("--png".into());
        drmap(
            dir.path(),
            &png_args.iter().map(String::as_str).collect::<Vec<_>>(),
        );
        let name = summary["name"].as_str().unwrap();
        let file = std::fs::read(out.join(format!("{name}.npy"))).unwrap();
        assert!(
            a.body == file,
            "{name}: /api/map differs from drmap map's NPY"
        );
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
        assert_eq!(summary["peak"], meta["maps"][0]["peak"]);
        assert_eq!(summary["stats"], meta["maps"][0]["stats"]);
        let png = server.post("/api/png", &job);
        assert_eq!(png.status, 200, "{}", png.text());
        let drawn = std::fs::read(out.join(format!("{name}.png"))).unwrap();
        assert!(
            png.body == drawn,
            "{name}: /api/png differs from drmap map --png"
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
}

#[test]
fn eval_is_drmap_evals_row_with_the_arm_and_its_drmes() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&["--preset", "panda"]);
    let q = [10.0, -20.5, 30.0, -100.0, 15.0, 95.0, 40.0];
    let a = server.post("/api/eval", &serde_json::json!({ "q": q }));
    assert_eq!(a.status, 200, "{}", a.text());
    let v: serde_json::Value = serde_json::from_slice(&a.body).unwrap();
    let header: Vec<String> = (1..=7).map(|k| format!("q{k}")).collect();
    let row: Vec<String> = q.iter().map(|x| x.to_string()).collect();
    std::fs::write(
        dir.path().join("in.csv"),
        format!("{}\n{}\n", header.join(","), row.join(",")),
    )
    .unwrap();
    let csv = drmap(
        dir.path(),
        &["eval", "--preset", "panda", "--configs", "in.csv"],
    );
    let mut lines = csv.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').skip(7).collect();
    let values: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .skip(7)
        .map(|x| x.parse().unwrap())
        .collect();
    let columns: Vec<&str> = v["columns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(columns, names);
    for (k, want) in values.iter().enumerate() {
        let got = v["values"][k].as_f64().unwrap_or(f64::NAN);
        assert!(
            got == *want || (got.is_nan() && want.is_nan()),
            "{}: {got} vs {want}",
            names[k]
        );
    }
    // the skeleton: the base, joint 1 … the hand; one DRME per link that has a DRMM, whose r
    // largest semi-axes (r: the link's generic rank) multiply to its DRMM
    let skeleton = v["skeleton"].as_array().unwrap();
    assert!(skeleton.len() >= 8, "{skeleton:?}");
    let arm: serde_json::Value =
        serde_json::from_slice(&server.request("GET", "/api/arm", b"").body).unwrap();
    let drmes = v["drmes"].as_array().unwrap();
    assert!(!drmes.is_empty());
    for e in drmes {
        let link = e["link"].as_u64().unwrap() as usize;
        let k = names
            .iter()
            .position(|n| *n == format!("drmm_{link}"))
            .unwrap();
        let semi: Vec<f64> = e["semi_axes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert!(semi[0] >= semi[1] && semi[1] >= semi[2] && semi[2] >= 0.0);
        let r = arm["ranks"]["drmm"][link - 1].as_u64().unwrap() as usize;
        let product: f64 = semi[..r].iter().product();
        let drmm = values[k];
        assert!(
            (product - drmm).abs() <= 1e-6 * drmm,
            "link {link} (rank {r}): {semi:?} vs {drmm}"
        );
    }
    assert!(v["hand_dme"]["semi_axes"][0].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_requests_get_their_status_and_the_server_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(&["--preset", "paper", "--max-cells", "10000"]);
    server.alive();
    // a bad job: the CLI's message
    let bad_axis =
        serde_json::json!({"axes": ["q2=1:179", "q4=1:179:10"], "index": "drmm", "link": 2});
    let a = server.post("/api/map", &bad_axis);
    assert_eq!(a.status, 400);
    let cli = drmap_error(
        dir.path(),
        &[
            "map",
            "--preset",
            "paper",
            "--axis",
            "q2=1:179",
            "--axis",
            "q4=1:179:10",
            "--link",
            "2",
            "--out",
            "o",
        ],
    );
    assert_eq!(a.error(), cli);
    server.alive();
    let bad_link =
        serde_json::json!({"axes": ["q2=1:179:10", "q4=1:179:10"], "index": "drmm", "link": 7});
    let a = server.post("/api/map", &bad_link);
    assert_eq!(a.status, 400);
    let cli = drmap_error(
        dir.path(),
        &[
            "map",
            "--preset",
            "paper",
            "--axis",
            "q2=1:179:10",
            "--axis",
            "q4=1:179:10",
            "--link",
            "7",
            "--out",
            "o",
        ],
    );
    assert_eq!(a.error(), cli);
    let a = server.post("/api/eval", &serde_json::json!({"q": [1, 2, 3]}));
    assert_eq!(a.status, 400);
    assert!(a.error().starts_with("q has 3 values"), "{}", a.error());
    // malformed JSON, unknown fields
    for body in [
        b"{\"axes\": [" as &[u8],
        b"[]",
        b"{\"axes\": [], \"colour\": 1}",
        b"\xff\xfe",
    ] {
        let a = server.request("POST", "/api/map", body);
        assert_eq!(a.status, 400, "{}", a.text());
        assert!(
            a.error().starts_with("malformed JSON request"),
            "{}",
            a.error()
        );
        server.alive();
    }
    // a body over 64 KiB, a map over --max-cells
    let big = vec![b' '; 64 * 1024 + 1];
    let a = server.request("POST", "/api/map", &big);
    assert_eq!(a.status, 413);
    assert!(a.error().contains("64 KiB"), "{}", a.error());
    server.alive();
    let exactly = {
        let mut body =
            serde_json::json!({"axes": ["q2=1:179:10", "q4=1:179:10"], "link": 2}).to_string();
        body.push_str(&" ".repeat(64 * 1024 - body.len()));
        body
    };
    assert_eq!(
        server
            .request("POST", "/api/map", exactly.as_bytes())
            .status,
        200
    );
    let huge = serde_json::json!({"axes": ["q2=1:179:101", "q4=1:179:100"], "link": 2});
    let a = server.post("/api/map", &huge);
    assert_eq!(a.status, 413);
    assert_eq!(
        a.error(),
        "the map has 10100 cells (101 × 100), more than this server's --max-cells 10000"
    );
    server.alive();
    // no such page, wrong methods
    for path in [
        "/nope",
        "/api",
        "/../Cargo.toml",
        "/explore.js/../../etc/passwd",
        "/api/map/x",
    ] {
        let a = server.request("GET", path, b"");
        assert_eq!(a.status, 404, "{path}");
        assert!(a.error().ends_with("no such page or API"));
    }
    for (method, path, allow) in [
        ("GET", "/api/map", "POST"),
        ("DELETE", "/api/eval", "POST"),
        ("POST", "/api/arm", "GET"),
        ("PUT", "/", "GET"),
        ("OPTIONS", "/api/map", "POST"),
    ] {
        let a = server.request(method, path, b"");
        assert_eq!(a.status, 405, "{method} {path}");
        assert_eq!(a.header("allow"), Some(allow), "{method} {path}");
    }
    // garbage on the wire, a chunked body, a client that says nothing
    for raw in [
        b"NOT HTTP\r\n\r\n" as &[u8],
        b"GET / HTTP/2.0\r\n\r\n",
        b"POST /api/map HTTP/1.1\r\nHost: x\r\nTransfer-Encoding: chunked\r\n\r\n0\r\n\r\n",
        b"",
    ] {
        let mut s = TcpStream::connect(&server.addr).unwrap();
        s.write_all(raw).unwrap();
        s.shutdown(std::net::Shutdown::Write).unwrap();
        let mut answer = Vec::new();
        let _ = s.read_to_end(&mut answer);
        if !raw.is_empty() {
            let status = Answer::parse(&answer).status;
            assert!((400..=505).contains(&status), "{status}");
        }
        server.alive();
    }
    let a = server.raw(
        "POST",
        "/api/map",
        &server.addr,
        "Content-Length: 99999999999\r\n",
        b"",
    );
    assert_eq!(a.status, 400);
    assert_eq!(a.error(), "more than one Content-Length header");
    server.alive();
    let mut s = TcpStream::connect(&server.addr).unwrap();
    s.write_all(
        format!(
            "POST /api/map HTTP/1.1\r\nHost: {}\r\nContent-Length: 99999999999\r\n\r\n",
            server.addr
        )
        .as_bytes(),
    )
    .unwrap();
    let mut answer = Vec::new();
    s.read_to_end(&mut answer).unwrap();
    assert_eq!(Answer::parse(&answer).status, 413);
    server.alive();
}

#[test]
fn only_the_served_address_and_its_own_page_are_answered_and_no_cors() {
    let server = Server::start(&["--preset", "paper"]);
    let port = server.addr.rsplit_once(':').unwrap().1.to_string();
    for host in [
        format!("evil.example:{port}"),
        format!("127.0.0.1.nip.io:{port}"),
        "127.0.0.1".to_string(),
        format!("127.0.0.1:{}", port.parse::<u16>().unwrap().wrapping_add(1)),
    ] {
        let a = server.raw("GET", "/api/arm", &host, "", b"");
        assert_eq!(a.status, 403, "{host}");
        assert!(
            a.error().contains("is not this server's address"),
            "{}",
            a.error()
        );
        let a = server.raw("GET", "/", &host, "", b"");
        assert_eq!(a.status, 403, "{host}");
    }
    let a = server.raw("GET", "/api/arm", &format!("localhost:{port}"), "", b"");
    assert_eq!(a.status, 200);
    let job = br#"{"axes": ["q2=1:179:10", "q4=1:179:10"], "link": 2}"#;
    let a = server.raw(
        "POST",
        "/api/map",
        &server.addr,
        "Origin: http://evil.example\r\n",
        job,
    );
    assert_eq!(a.status, 403);
    let own = format!("Origin: http://{}\r\n", server.addr);
    let a = server.raw("POST", "/api/map", &server.addr, &own, job);
    assert_eq!(a.status, 200);
    for path in ["/", "/explore.js", "/explore.css", "/api/arm"] {
        let a = server.raw(
            "GET",
            path,
            &server.addr,
            "Origin: http://evil.example\r\n",
            b"",
        );
        assert!(a.status == 403 || a.status == 200);
        let a = server.request("GET", path, b"");
        assert_eq!(a.status, 200, "{path}");
        assert!(
            a.headers
                .iter()
                .all(|(n, _)| !n.starts_with("access-control-")),
            "{path}: {:?}",
            a.headers
        );
    }
    let page = server.request("GET", "/", b"");
    assert!(
        page.header("content-security-policy")
            .unwrap()
            .contains("default-src 'none'")
    );
    assert!(page.text().contains("explore.js"));
}

#[test]
fn ctrl_c_exits_130_and_leaves_nothing_behind() {
    let server = Server::start(&["--preset", "paper"]);
    server.alive();
    let mut server = server;
    let sent = Command::new("kill")
        .arg("-INT")
        .arg(server.child.id().to_string())
        .status()
        .unwrap();
    assert!(sent.success());
    let start = Instant::now();
    let code = loop {
        if let Some(status) = server.child.try_wait().unwrap() {
            break status.code();
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "still serving 10 s after SIGINT"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(code, Some(130));
    let mut stderr = String::new();
    server
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    assert_eq!(
        stderr.lines().last(),
        Some("Error: interrupted"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_dir(server._dir.path()).unwrap().count(), 0);
    assert!(
        TcpStream::connect(&server.addr).is_err(),
        "the port is closed"
    );
}

#[test]
fn the_snapshot_is_one_file_that_carries_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "explore",
        "--preset",
        "paper",
        "--axis",
        "q2=1:179:64",
        "--axis",
        "q4=1:179:48",
        "--set",
        "q1=-q2/2",
        "--set",
        "q3=-(q2+q4)/2",
        "--link",
        "2",
        "--backend",
        "cpu",
        "--html",
        "view.html",
    ];
    drmap(dir.path(), &args);
    let page = std::fs::read_to_string(dir.path().join("view.html")).unwrap();
    assert!(page.len() < 20_000_000);
    assert!(!page.contains("src=\"explore.js\"") && !page.contains("href=\"explore.css\""));
    assert!(!page.contains("http://") && !page.contains("https://"));
    let start = page.find("id=\"drmap-snapshot\">").unwrap() + "id=\"drmap-snapshot\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    let data: serde_json::Value =
        serde_json::from_str(&page[start..end].replace("<\\/", "</")).unwrap();
    assert_eq!(data["grid"]["rows"].as_array().unwrap().len(), 64);
    assert_eq!(data["grid"]["cols"].as_array().unwrap().len(), 48);
    drmap(
        dir.path(),
        &[
            "map",
            "--preset",
            "paper",
            "--axis",
            "q2=1:179:64",
            "--axis",
            "q4=1:179:48",
            "--set",
            "q1=-q2/2",
            "--set",
            "q3=-(q2+q4)/2",
            "--link",
            "2",
            "--backend",
            "cpu",
            "--out",
            "m",
        ],
    );
    let npy = std::fs::read(dir.path().join("m/drmm_2.npy")).unwrap();
    assert_eq!(data["map"]["npy"].as_str().unwrap(), base64(&npy));
    // nothing else was written
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["m", "view.html"]);
}

fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in bytes.chunks(3) {
        let n = (chunk[0] as u32) << 16
            | (*chunk.get(1).unwrap_or(&0) as u32) << 8
            | *chunk.get(2).unwrap_or(&0) as u32;
        for k in 0..4 {
            out.push(if k <= chunk.len() {
                ABC[(n >> (18 - 6 * k) & 63) as usize] as char
            } else {
                '='
            });
        }
    }
    out
}
