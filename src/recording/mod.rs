//! Recording: frames travel from the simulation thread over a bounded crossbeam channel to a
//! recorder thread that owns the `rerun::RecordingStream`. The simulation never waits: when
//! the channel is full a frame is skipped and counted.

pub mod frame;
pub mod log;
pub mod style;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::thread::JoinHandle;

use crossbeam_channel::{Sender, TrySendError, bounded};

use frame::{Frame, Scene, Segment};

/// Where the recording goes.
#[derive(Clone, Debug, PartialEq)]
pub enum Sink {
    /// Save to an `.rrd` file.
    File(PathBuf),
    /// Stream to a running viewer at this gRPC URL (None: Rerun's default address).
    Connect(Option<String>),
    /// Spawn a viewer (`rerun` on PATH) and stream to it.
    Spawn,
}

/// Messages to the recorder thread, in order.
#[derive(Debug)]
pub enum Message {
    Scene(Box<Scene>),
    Segment(Box<Segment>),
    Frame(Box<Frame>),
    /// Analysis of the averaging window, with the fields it was made from (for figures).
    Results(
        Box<(
            crate::measure::analysis::Results,
            Vec<crate::measure::fields::BinFields>,
        )>,
    ),
    /// Final text (summary of the run), logged before the stream is flushed.
    Summary(String),
}

/// Handle of the recorder thread.
pub struct Recorder {
    sender: Option<Sender<Message>>,
    handle: Option<JoinHandle<anyhow::Result<()>>>,
    skipped: Arc<AtomicU64>,
    sent: u64,
}

/// Frames that may wait in the channel before new ones are skipped.
pub const CHANNEL_CAPACITY: usize = 8;

impl Recorder {
    /// Opens the sink and starts the recorder thread.
    pub fn start(sink: Sink, app_id: &str) -> anyhow::Result<Self> {
        let rec = log::open(&sink, app_id)?;
        let (sender, receiver) = bounded::<Message>(CHANNEL_CAPACITY);
        let handle = std::thread::Builder::new().name("recorder".into()).spawn(
            move || -> anyhow::Result<()> {
                let mut segment: Option<Segment> = None;
                for message in receiver {
                    match message {
                        Message::Scene(scene) => log::log_scene(&rec, &scene)?,
                        Message::Segment(s) => {
                            log::log_segment(&rec, &s)?;
                            segment = Some(*s);
                        }
                        Message::Frame(f) => {
                            if let Some(s) = &segment {
                                log::log_frame(&rec, &f, s)?;
                            }
                        }
                        Message::Results(r) => log::log_results(&rec, &r.0, &r.1)?,
                        Message::Summary(text) => log::log_summary(&rec, &text)?,
                    }
                }
                rec.flush_blocking()?;
                Ok(())
            },
        )?;
        Ok(Self {
            sender: Some(sender),
            handle: Some(handle),
            skipped: Arc::new(AtomicU64::new(0)),
            sent: 0,
        })
    }

    /// Sends a message that must arrive (scene, segment, summary): waits if the channel is full.
    pub fn send(&self, message: Message) {
        if let Some(s) = &self.sender {
            // A closed channel means the recorder failed; `finish` reports why.
            let _ = s.send(message);
        }
    }

    /// Offers a frame without waiting; returns false (and counts it) if it was skipped.
    pub fn offer(&mut self, frame: Frame) -> bool {
        let Some(s) = &self.sender else { return false };
        match s.try_send(Message::Frame(Box::new(frame))) {
            Ok(()) => {
                self.sent += 1;
                true
            }
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.skipped.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Frames skipped because the recorder was busy.
    pub fn skipped(&self) -> u64 {
        self.skipped.load(Ordering::Relaxed)
    }

    /// Frames handed to the recorder.
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// Closes the channel, waits for everything to be written and flushed.
    pub fn finish(&mut self) -> anyhow::Result<()> {
        self.sender.take();
        match self.handle.take() {
            Some(h) => h
                .join()
                .map_err(|_| anyhow::anyhow!("the recorder thread panicked"))?,
            None => Ok(()),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}
