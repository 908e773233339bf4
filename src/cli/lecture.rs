//! `shearband lecture`: one settled bed in memory, steered from one browser page (Rerun's
//! web viewer beside the controls, [`shearband::lecture`]); Ctrl-C ends it and writes the
//! outputs `interactive` writes at `quit`.

use std::net::IpAddr;
use std::path::PathBuf;

use shearband::lecture::{Lecture, Options};

use super::args::{PresetArgs, RunArgs, SinkArgs};
use super::interactive::write_session;
use super::open::open_session;
use super::signals::Stop;

#[derive(clap::Args, Clone)]
pub struct LectureArgs {
    #[command(flatten)]
    pub preset: PresetArgs,
    /// Settled bed to start from (prepared and cached under recordings/beds/ if absent).
    #[arg(long)]
    pub bed: Option<PathBuf>,
    /// Address the page, the viewer and its stream bind. Loopback (the default) serves this
    /// machine only; any other (0.0.0.0 opens it to a room) needs the printed token to steer.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Port of the lecture page.
    #[arg(long, default_value_t = 9000)]
    pub port: u16,
    /// Port of the web viewer the page shows.
    #[arg(long, default_value_t = 9090)]
    pub web_port: u16,
    /// Port of the viewer's gRPC stream.
    #[arg(long, default_value_t = 9876)]
    pub grpc_port: u16,
    /// Recording file (default recordings/<preset>-kc<kc>-live.rrd).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Stream only, save no .rrd.
    #[arg(long)]
    pub no_save: bool,
    /// Folder for the results written at the end (default: beside the recording).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// Replace outputs named with --out or --results that exist.
    #[arg(long)]
    pub overwrite: bool,
}

impl LectureArgs {
    /// The options of the `--web` session a lecture is.
    fn run_args(&self) -> RunArgs {
        RunArgs {
            preset: self.preset.clone(),
            bed: self.bed.clone(),
            sinks: SinkArgs {
                out: self.out.clone(),
                connect: None,
                spawn: false,
                web: true,
                web_bind: self.bind.to_string(),
                web_port: self.web_port,
                grpc_port: self.grpc_port,
                no_save: self.no_save,
                no_record: false,
                force_slab: None,
            },
            resume: None,
            results: self.results.clone(),
            overwrite: self.overwrite,
            plan: None,
            task: None,
        }
    }
}

pub fn lecture(args: &LectureArgs) -> anyhow::Result<()> {
    let (session, outputs) = open_session(&args.run_args(), false)?;
    let options = Options {
        bind: args.bind,
        port: args.port,
        web_port: args.web_port,
        grpc_port: args.grpc_port,
    };
    let lecture = Lecture::start(session.with_reset_point(), &options)?;
    eprintln!("lecture: open {}", lecture.url());
    if let Some(token) = lecture.token() {
        eprintln!(
            "  steering needs the token {token} (in the URL above); without it the page \
             only watches: http://{}/",
            lecture.addr()
        );
        if args.bind.is_unspecified() {
            eprintln!(
                "  {} listens on every address: in the room, use this machine's address \
                 in its place",
                args.bind
            );
        }
    }
    eprintln!("  Ctrl-C ends the lecture and writes its outputs");
    let stop = Stop::on_signals()?;
    let session = lecture.serve_until(&stop.flag);
    write_session(session, &outputs)?;
    shearband::recording::stop_serving();
    Ok(())
}
