//! The lecture's HTTP routes: `GET /` the page, `GET /state` the readout as JSON, `POST
//! /control` one line of the control language (the reply as plain text, its status code
//! saying whether it was applied).

use std::io::Read;
use std::sync::Arc;

use tiny_http::{Header, Method, Request, Response};

use super::steer::{Reply, Steering};
use crate::trade::TABLE_ONE_KC;

/// The page: HTML, CSS and JavaScript in one file, shipped in the binary.
const PAGE: &str = include_str!("page.html");

/// The longest control line accepted \[bytes\].
const MAX_LINE: u64 = 1024;

/// What the routes answer from.
pub(super) struct Site {
    pub steering: Arc<Steering>,
    pub token: Option<String>,
    pub web_port: u16,
    pub grpc_port: u16,
}

impl Site {
    /// Answers one request (on its own thread: a run's request waits for the run).
    pub fn answer(&self, mut request: Request) {
        let (path, query) = request
            .url()
            .split_once('?')
            .map_or((request.url().to_string(), String::new()), |(p, q)| {
                (p.to_string(), q.to_string())
            });
        let steers = self.steers(&query);
        let response = match (request.method(), path.as_str()) {
            (Method::Get, "/" | "/index.html") => {
                Response::from_string(PAGE).with_header(content_type("text/html; charset=utf-8"))
            }
            (Method::Get, "/state") => Response::from_string(self.state(steers).to_string())
                .with_header(content_type("application/json")),
            (Method::Post, "/control") => {
                let reply = if !steers {
                    Reply::refused(
                        403,
                        "steering needs the token of the URL printed where the lecture was \
                         started; without it the page only watches",
                    )
                } else if !same_origin(&request) {
                    Reply::refused(403, "a control request from another site's page")
                } else {
                    match read_line(&mut request) {
                        Ok(line) => self.steering.submit(&line),
                        Err(refusal) => refusal,
                    }
                };
                text(reply)
            }
            (_, "/control") => text(Reply::refused(405, "POST a control line to /control")),
            (_, "/" | "/index.html" | "/state") => {
                text(Reply::refused(405, "only GET is served here"))
            }
            _ => text(Reply::refused(404, &format!("no page {path}"))),
        };
        let _ = request.respond(response);
    }

    /// Whether a request with this query may steer: always on loopback (no token), else
    /// with the token.
    fn steers(&self, query: &str) -> bool {
        match &self.token {
            None => true,
            Some(token) => query
                .split('&')
                .filter_map(|kv| kv.split_once('='))
                .any(|(k, v)| k == "token" && v == token),
        }
    }

    /// The page's state: the readout, whether a run holds the session, whether this page
    /// steers, where its viewer is and the kc values it offers.
    fn state(&self, steers: bool) -> serde_json::Value {
        serde_json::json!({
            "readout": self.steering.readout(),
            "running": self.steering.running(),
            "steers": steers,
            "web_port": self.web_port,
            "grpc_port": self.grpc_port,
            "table_one_kc": TABLE_ONE_KC,
        })
    }
}

/// The request's body as one line, or why not.
fn read_line(request: &mut Request) -> Result<String, Reply> {
    let mut body = Vec::new();
    request
        .as_reader()
        .take(MAX_LINE + 1)
        .read_to_end(&mut body)
        .map_err(|e| Reply::refused(400, &format!("reading the request: {e}")))?;
    if body.len() as u64 > MAX_LINE {
        return Err(Reply::refused(
            413,
            &format!("a control line has at most {MAX_LINE} bytes"),
        ));
    }
    let line =
        String::from_utf8(body).map_err(|_| Reply::refused(400, "a control line is UTF-8 text"))?;
    if line.trim_end_matches(['\r', '\n']).contains('\n') {
        return Err(Reply::refused(400, "one control line per request"));
    }
    Ok(line)
}

/// False where a browser says the request comes from a page of another origin (a site the
/// lecturer has open must not steer the lecture): its `Origin` must name this host.
fn same_origin(request: &Request) -> bool {
    let header = |name: &'static str| {
        request
            .headers()
            .iter()
            .find(|h| h.field.equiv(name))
            .map(|h| h.value.as_str().to_string())
    };
    match (header("Origin"), header("Host")) {
        (None, _) => true,
        (Some(origin), Some(host)) => origin == format!("http://{host}"),
        (Some(_), None) => false,
    }
}

fn content_type(value: &str) -> Header {
    Header::from_bytes("Content-Type", value).expect("a valid header")
}

fn text(reply: Reply) -> Response<std::io::Cursor<Vec<u8>>> {
    Response::from_string(reply.text)
        .with_status_code(reply.code)
        .with_header(content_type("text/plain; charset=utf-8"))
}
