//! The page's API (docs/explore.md#the-api): `GET /api/arm`, `POST /api/map` (the NPY bytes of
//! `drmap map`), `POST /api/png` (its `--png` picture), `POST /api/eval` (`drmap eval`'s row, the
//! arm and its DRMEs), and the page itself. Every answer to a bad request is
//! `{"error": message}` with the command line's message; a request whose `Host` is not this
//! server's address is refused before anything else is read from it.

use super::http::{Request, Response};
use super::{Explorer, page, task_name};
use crate::error::{Error, Result};
use crate::export::pictures::{MapPictureOptions, map_picture, unit_of};
use crate::export::plot::{COLORMAPS, Colormap};
use crate::indices::Kind;
use crate::model::Model;
use crate::run::explore::{Backends, MapBytes, point};
use crate::run::select::{BackendChoice, BackendSpec, JobSpec};
use crate::values::Precision;
use serde::Deserialize;
use serde_json::{Value, json};
use std::net::{IpAddr, SocketAddr};

/// The API of one explorer served at one address.
pub struct Api {
    explorer: Explorer,
    addr: SocketAddr,
    /// Opened backends, kept: a GPU's pipelines are built once.
    backends: Backends,
}

/// The body of `POST /api/map` and `POST /api/png`; a field left out is `None` (empty).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRequest {
    /// Two (or one, or three) `qK=from:to:steps`.
    pub axes: Vec<String>,
    /// `qK=EXPR` for the other joints.
    #[serde(default)]
    pub set: Vec<String>,
    /// The index [default: drmm].
    pub index: Option<String>,
    /// Its link, for per-link indices.
    pub link: Option<usize>,
    /// `f32` or `f64` [default: the server's].
    pub precision: Option<String>,
    /// `auto`, `gpu`, `cpu`, `reference` [default: the server's].
    pub backend: Option<String>,
    /// `position` or `pose` [default: the arm's].
    pub task: Option<String>,
    /// The picture's colour map (`/api/png`).
    pub colormap: Option<String>,
    /// Colour by log10 (`/api/png`).
    pub log: Option<bool>,
}

/// The body of `POST /api/eval`; a field left out is `None`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalRequest {
    /// The configuration, degrees or metres, q1 first.
    pub q: Vec<f64>,
    /// `position` or `pose` [default: the arm's].
    pub task: Option<String>,
}

/// A failure with its status.
struct Failure(u16, String);

impl From<Error> for Failure {
    fn from(e: Error) -> Failure {
        let status = match e {
            Error::Device(_) => 500,
            Error::Interrupted => 503,
            _ => 400,
        };
        Failure(status, e.to_string())
    }
}

type Answer = std::result::Result<Response, Failure>;

impl Api {
    /// The API of `explorer` served at `addr`.
    pub fn new(explorer: Explorer, addr: SocketAddr) -> Api {
        Api {
            explorer,
            addr,
            backends: Backends::new(),
        }
    }

    /// The answer to one request.
    pub fn answer(&mut self, request: &Request) -> Response {
        if let Err(Failure(status, message)) = self.check_origin(request) {
            return Response::error(status, &message);
        }
        let answered = match (request.method.as_str(), request.path.as_str()) {
            ("GET", "/") => Ok(page::index()),
            ("GET", "/explore.js") => Ok(page::script()),
            ("GET", "/explore.css") => Ok(page::styles()),
            ("GET", "/api/arm") => self.arm(request),
            ("POST", "/api/map") => self.map(request),
            ("POST", "/api/png") => self.png(request),
            ("POST", "/api/eval") => self.eval(request),
            (_, "/" | "/explore.js" | "/explore.css" | "/api/arm") => Err(Failure(
                405,
                format!("{} {}: only GET", request.method, request.path),
            )),
            (_, "/api/map" | "/api/png" | "/api/eval") => Err(Failure(
                405,
                format!("{} {}: only POST", request.method, request.path),
            )),
            (_, path) => Err(Failure(404, format!("{path}: no such page or API"))),
        };
        match answered {
            Ok(r) => r,
            Err(Failure(405, message)) => {
                let allow = if request.path.starts_with("/api/") && request.path != "/api/arm" {
                    "POST"
                } else {
                    "GET"
                };
                Response::error(405, &message).with_header("Allow", allow)
            }
            Err(Failure(status, message)) => Response::error(status, &message),
        }
    }

    /// Refuses a request whose `Host` is not this server's address (a page of another site
    /// that reaches it through DNS rebinding names its own host), and a `POST` sent by a page of
    /// another origin.
    fn check_origin(&self, request: &Request) -> std::result::Result<(), Failure> {
        let served = super::url_of(self.addr);
        let Some(host) = request.header("host") else {
            return Err(Failure(
                403,
                format!("no Host header: this server answers requests for {served} only"),
            ));
        };
        if !self.host_allowed(host) {
            return Err(Failure(
                403,
                format!(
                    "Host '{host}' is not this server's address: it answers requests for {served} \
                     only"
                ),
            ));
        }
        if let Some(origin) = request.header("origin")
            && origin != format!("http://{host}")
        {
            return Err(Failure(
                403,
                format!("Origin '{origin}': this server answers its own page only ({served})"),
            ));
        }
        Ok(())
    }

    /// Whether `host` names this server: its own IP address and port, or `localhost` with its
    /// port where it listens on loopback or every address (then any IP literal of this port too).
    fn host_allowed(&self, host: &str) -> bool {
        let Some((name, port)) = split_host(host) else {
            return false; // a port is always part of the address served
        };
        if port != self.addr.port() {
            return false;
        }
        let ip = self.addr.ip();
        match name.parse::<IpAddr>() {
            Ok(given) => given == ip || ip.is_unspecified(),
            Err(_) => {
                name.eq_ignore_ascii_case("localhost") && (ip.is_loopback() || ip.is_unspecified())
            }
        }
    }

    /// `GET /api/arm[?task=pose]`.
    fn arm(&mut self, request: &Request) -> Answer {
        let task = query_value(&request.query, "task");
        Ok(json_response(&arm_json(
            &mut self.explorer,
            task.as_deref(),
        )?))
    }

    /// Computes the map of a request's body: the job as `drmap map` builds it from the same
    /// arguments, refused (413) beyond `--max-cells` before anything is built for it.
    fn compute(
        &mut self,
        body: &[u8],
    ) -> std::result::Result<(MapBytes, MapRequest, Vec<String>), Failure> {
        let request: MapRequest = parse_json(body)?;
        let model = self.explorer.model_for(request.task.as_deref())?.clone();
        let spec = JobSpec {
            slice: None,
            axes: request.axes.clone(),
            set: request.set.clone(),
            index: vec![request.index.clone().unwrap_or_else(|| "drmm".into())],
            links: request.link.into_iter().collect(),
            ..self.explorer.options().job.clone()
        };
        let slice = spec.slice(&model.joint_names())?;
        let max = self.explorer.options().max_cells;
        if slice.len() > max {
            let dims: Vec<String> = slice.dims().iter().map(usize::to_string).collect();
            return Err(Failure(
                413,
                format!(
                    "the map has {} cells ({}), more than this server's --max-cells {max}",
                    slice.len(),
                    dims.join(" × ")
                ),
            ));
        }
        let job = spec.job(model)?;
        let start = &self.explorer.options().backend;
        let backend = BackendSpec {
            choice: match &request.backend {
                Some(name) => BackendChoice::parse(name)?,
                None => start.choice,
            },
            precision: match request.precision.as_deref() {
                None => start.precision,
                Some("f32") => Precision::F32,
                Some("f64") => Precision::F64,
                Some(other) => {
                    return Err(Failure(
                        400,
                        format!("precision '{other}': expected f32 or f64"),
                    ));
                }
            },
            adapter: start.adapter.clone(),
        };
        let (bytes, notes) = self.backends.map(&backend, &job)?;
        Ok((bytes, request, notes))
    }

    /// `POST /api/map`: the NPY bytes, what map.json says of the map in `X-Drmap-Map`, and the
    /// engine's time in `X-Drmap-Compute-Seconds`.
    fn map(&mut self, request: &Request) -> Answer {
        let (bytes, _, notes) = self.compute(&request.body)?;
        let summary = map_summary(&bytes, &notes);
        Ok(Response::new(200, "application/octet-stream", bytes.npy)
            .with_header(
                "X-Drmap-Compute-Seconds",
                &format!("{}", bytes.meta.timings.compute_s),
            )
            .with_header("X-Drmap-Map", &ascii_json(&summary)))
    }

    /// `POST /api/png`: the picture `drmap map --png` draws of the same map.
    fn png(&mut self, request: &Request) -> Answer {
        let (bytes, map_request, _) = self.compute(&request.body)?;
        if bytes.meta.axes.len() != 2 {
            return Err(Failure(
                400,
                "pictures of explore's maps have two axes".into(),
            ));
        }
        let opts = MapPictureOptions {
            colormap: Colormap::from_flag(map_request.colormap.as_deref())?,
            log: map_request.log.unwrap_or(false),
            ..MapPictureOptions::default()
        };
        let img = map_picture(&bytes.meta, 0, &bytes.values(), &opts)?;
        Ok(Response::new(200, "image/png", png_bytes(&img)?))
    }

    /// `POST /api/eval`.
    fn eval(&mut self, request: &Request) -> Answer {
        let body: EvalRequest = parse_json(&request.body)?;
        let model = self.explorer.model_for(body.task.as_deref())?.clone();
        Ok(json_response(&eval_json(&self.explorer, &model, &body.q)?))
    }
}

/// The arm as the page needs it: joints (name, kind, unit, limits, the range a slider takes),
/// ranks, `eval`'s columns with their units, the indices and their links, the tasks, the
/// starting view, the colour maps, the limits of the server.
pub fn arm_json(explorer: &mut Explorer, task: Option<&str>) -> Result<Value> {
    let start = explorer.start().clone();
    let tasks: Vec<&str> = explorer.tasks().into_iter().map(task_name).collect();
    let max_cells = explorer.options().max_cells;
    let model = explorer.model_for(task)?.clone();
    let columns = crate::run::eval::Columns::of(&model).header();
    let ranks = model.ranks();
    let units: serde_json::Map<String, Value> = columns
        .iter()
        .map(|c| (c.clone(), json!(unit_of(c, ranks))))
        .collect();
    let indices: Vec<Value> = Kind::ALL
        .iter()
        .map(|&kind| {
            json!({
                "name": kind.name(),
                "per_link": kind.per_link(),
                "links": if kind.per_link() { ranks.links(kind) } else { vec![] },
            })
        })
        .filter(|v| {
            !v["per_link"].as_bool().unwrap_or(false)
                || !v["links"].as_array().is_some_and(|a| a.is_empty())
        })
        .collect();
    let joints: Vec<Value> = model
        .joints
        .iter()
        .enumerate()
        .map(|(k, j)| {
            let (from, to) = crate::analysis::atlas::axis_span(&model, k);
            json!({
                "name": j.name,
                "kind": j.kind,
                "unit": j.unit(),
                "limits": j.limits.map(|l| l.map(|x| j.to_user(x))),
                "range": [from, to],
            })
        })
        .collect();
    let colormaps: serde_json::Map<String, Value> = COLORMAPS
        .iter()
        .map(|name| {
            let map = Colormap::from_name(name).expect("a known name");
            let table: Vec<u8> = (0..256).flat_map(|i| map.color(i as f64 / 255.0)).collect();
            (name.to_string(), json!(table))
        })
        .collect();
    Ok(json!({
        "name": model.name,
        "n": model.n(),
        "planar": model.is_planar(),
        "task": task_name(model.task),
        "tasks": tasks,
        "joints": joints,
        "ranks": ranks,
        "columns": columns,
        "units": units,
        "indices": indices,
        "start": start,
        "colormaps": colormaps,
        "nan_color": crate::export::plot::NAN_COLOR,
        "max_cells": max_cells,
        "version": env!("CARGO_PKG_VERSION"),
    }))
}

/// `POST /api/eval`'s answer at `q` (degrees or metres).
pub fn eval_json(explorer: &Explorer, model: &Model, q: &[f64]) -> Result<Value> {
    let opts = explorer.index_options(model)?;
    let dir = reach_dir(explorer, model)?;
    let p = point(model, q, &opts, &dir)?;
    let ranks = model.ranks();
    Ok(json!({
        "q": p.q,
        "columns": p.columns,
        "values": p.values,
        "skeleton": p.skeleton,
        "hand_axes": p.hand_axes,
        "hand_singular": p.hand_singular,
        "drmes": p.drmes,
        "hand_dme": p.hand_dme,
        "unit": unit_of("reach_1", ranks),
    }))
}

/// The reach direction of the options (default +z).
pub fn reach_dir(explorer: &Explorer, model: &Model) -> Result<nalgebra::Vector3<f64>> {
    match &explorer.options().job.reach_dir {
        Some(text) => crate::run::eval::parse_dir(text, model)
            .map_err(|e| Error::Argument(format!("--reach-dir: {e}"))),
        None => Ok(nalgebra::Vector3::z()),
    }
}

/// What the page needs of a computed map beside its values: its name and unit, the axes and the
/// slice (every joint as an affine function of the axes), statistics and peak, the backend and
/// its time, and any note (a fallback to the CPU).
pub fn map_summary(bytes: &MapBytes, notes: &[String]) -> Value {
    let meta = &bytes.meta;
    let entry = &meta.maps[0];
    let unit = meta
        .ranks
        .as_ref()
        .map_or(String::new(), |r| unit_of(&entry.name, r));
    json!({
        "name": entry.name,
        "unit": unit,
        "shape": meta.shape,
        "axes": meta.axes,
        "joints": meta.slice.joints,
        "axis_joints": meta.slice.axes.iter().map(|a| a.joint).collect::<Vec<_>>(),
        "set": meta.slice.set,
        "stats": entry.stats,
        "peak": entry.peak,
        "outside_limits": meta.outside_limits,
        "backend": meta.backend,
        "adapter": meta.adapter,
        "precision": meta.precision,
        "compute_s": meta.timings.compute_s,
        "notes": notes,
    })
}

/// JSON with every non-ASCII character escaped, fit for a header.
pub fn ascii_json(value: &Value) -> String {
    let text = serde_json::to_string(value).expect("JSON serialises");
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_ascii() && !c.is_ascii_control() {
            out.push(c);
        } else {
            let mut units = [0u16; 2];
            for u in c.encode_utf16(&mut units) {
                out.push_str(&format!("\\u{u:04x}"));
            }
        }
    }
    out
}

/// A PNG file's bytes.
pub fn png_bytes(img: &image::RgbImage) -> Result<Vec<u8>> {
    let mut out = std::io::Cursor::new(Vec::new());
    img.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| Error::Argument(format!("cannot encode the picture: {e}")))?;
    Ok(out.into_inner())
}

/// A JSON answer.
fn json_response(value: &Value) -> Response {
    Response::new(
        200,
        "application/json",
        serde_json::to_vec(value).expect("JSON serialises"),
    )
}

/// The body as JSON of type T; malformed JSON and unknown fields get 400 with serde's message.
fn parse_json<T: serde::de::DeserializeOwned>(body: &[u8]) -> std::result::Result<T, Failure> {
    serde_json::from_slice(body).map_err(|e| Failure(400, format!("malformed JSON request: {e}")))
}

/// A `Host` header's name (an IPv6 literal without its brackets) and port.
fn split_host(host: &str) -> Option<(&str, u16)> {
    let (name, port) = match host.strip_prefix('[') {
        Some(rest) => {
            let (inside, after) = rest.split_once(']')?;
            (inside, after.strip_prefix(':')?)
        }
        None => {
            let (name, port) = host.rsplit_once(':')?;
            if name.contains(':') {
                return None;
            }
            (name, port)
        }
    };
    if name.is_empty() {
        return None;
    }
    Some((name, port.parse().ok()?))
}

/// The value of `key` in a query string (`task=pose&x=1`), without percent-decoding (the
/// values this API takes are plain words).
fn query_value(query: &str, key: &str) -> Option<String> {
    query
        .split('&')
        .filter_map(|pair| pair.split_once('='))
        .find(|(k, _)| *k == key)
        .map(|(_, v)| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::explore::{ArmOrigin, ExploreOptions};
    use crate::run::select::{ArmSource, ArmSpec};

    fn api(addr: &str) -> Api {
        let e = Explorer::new(
            ArmOrigin::Spec(ArmSpec::new(ArmSource::Preset("paper".into()))),
            ExploreOptions::default(),
        )
        .unwrap();
        Api::new(e, addr.parse().unwrap())
    }

    #[test]
    fn only_the_served_address_is_answered() {
        let local = api("127.0.0.1:8150");
        for host in ["127.0.0.1:8150", "localhost:8150", "LOCALHOST:8150"] {
            assert!(local.host_allowed(host), "{host}");
        }
        for host in [
            "127.0.0.1:8151",
            "127.0.0.1",
            "evil.example:8150",
            "127.0.0.2:8150",
            "[::1]:8150",
            "localhost.evil.example:8150",
            ":8150",
            "",
        ] {
            assert!(!local.host_allowed(host), "{host}");
        }
        let v6 = api("[::1]:9000");
        assert!(v6.host_allowed("[::1]:9000") && v6.host_allowed("localhost:9000"));
        assert!(!v6.host_allowed("::1:9000"));
        let all = api("0.0.0.0:9000");
        assert!(all.host_allowed("192.168.1.5:9000") && all.host_allowed("localhost:9000"));
        assert!(!all.host_allowed("rebind.example:9000"));
        let lan = api("192.168.1.5:9000");
        assert!(!lan.host_allowed("localhost:9000") && lan.host_allowed("192.168.1.5:9000"));
    }

    #[test]
    fn header_json_is_ascii() {
        let v = json!({"unit": "m s⁻²/(N m)", "x": [1.5, null]});
        let text = ascii_json(&v);
        assert!(text.is_ascii(), "{text}");
        assert_eq!(serde_json::from_str::<Value>(&text).unwrap(), v);
    }
}
