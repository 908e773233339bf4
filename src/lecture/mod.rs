//! `shearband lecture`'s control channel: one page with Rerun's web viewer (served by the
//! recording's web sink) beside a control panel, whose requests are lines of the control
//! language applied to one session ([`steer`]).
//!
//! The page and its state are served over plain HTTP ([`tiny_http`], already in the tree
//! through the SDK's web viewer). Bound to loopback, anyone on this machine steers; bound to
//! any other address, steering needs the token drawn at start and printed in the URL, and a
//! page without it only watches.

mod routes;
pub mod steer;

use std::net::{IpAddr, SocketAddr};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::thread::JoinHandle;

use anyhow::Context;

use crate::session::Session;
use steer::{Steering, Worker};

/// Where the page is served and where its viewer is.
#[derive(Clone, Debug)]
pub struct Options {
    /// Address of the page (and, by the caller, of the viewer and its stream).
    pub bind: IpAddr,
    /// Port of the page (0: any free port).
    pub port: u16,
    /// Ports of the web viewer and its gRPC stream, which the page's frame loads from the
    /// host the page came from.
    pub web_port: u16,
    pub grpc_port: u16,
}

/// A lecture being served: the page, and the channel to its session.
pub struct Lecture {
    server: Arc<tiny_http::Server>,
    acceptor: Option<JoinHandle<()>>,
    steering: Arc<Steering>,
    worker: Worker,
    session: Session,
    addr: SocketAddr,
    token: Option<String>,
}

impl Lecture {
    /// Serves the page for `session` (its commands are applied by [`Lecture::serve_until`]).
    pub fn start(session: Session, options: &Options) -> anyhow::Result<Self> {
        let token = (!options.bind.is_loopback()).then(draw_token).transpose()?;
        let server = tiny_http::Server::http((options.bind, options.port))
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| {
                format!(
                    "cannot serve the lecture page on {}:{}",
                    options.bind, options.port
                )
            })?;
        let server = Arc::new(server);
        let addr = server
            .server_addr()
            .to_ip()
            .context("the lecture page has no IP address")?;
        let (steering, worker, session) = steer::channel(session);
        let site = Arc::new(routes::Site {
            steering: Arc::clone(&steering),
            token: token.clone(),
            web_port: options.web_port,
            grpc_port: options.grpc_port,
        });
        let acceptor = {
            let server = Arc::clone(&server);
            std::thread::Builder::new()
                .name("lecture-http".into())
                .spawn(move || {
                    for request in server.incoming_requests() {
                        let site = Arc::clone(&site);
                        // A run's request waits for the run: each request has its thread.
                        let _ = std::thread::Builder::new()
                            .name("lecture-request".into())
                            .spawn(move || site.answer(request));
                    }
                })?
        };
        Ok(Self {
            server,
            acceptor: Some(acceptor),
            steering,
            worker,
            session,
            addr,
            token,
        })
    }

    /// The address the page is served at.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The token that steering needs (None on loopback, where none is needed).
    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// The page's URL, with the token where one is needed.
    pub fn url(&self) -> String {
        let query = self
            .token
            .as_ref()
            .map_or(String::new(), |t| format!("?token={t}"));
        format!("http://{}/{query}", self.addr)
    }

    /// Applies the page's commands to the session on this thread until `stop` is set (a
    /// run in progress is paused then), stops serving and hands the session back.
    pub fn serve_until(mut self, stop: &AtomicBool) -> Session {
        let session = self.worker.serve(self.session, &self.steering, stop);
        self.server.unblock();
        if let Some(a) = self.acceptor.take() {
            let _ = a.join();
        }
        session
    }
}

/// 128 random bits from the operating system, as hex.
fn draw_token() -> anyhow::Result<String> {
    use std::io::Read;
    let mut bytes = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut bytes))
        .context("cannot draw the steering token from /dev/urandom")?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}
