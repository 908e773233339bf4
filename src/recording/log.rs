//! Rerun logging of scenes, segments and frames (placeholder stubs, being written).

use super::Sink;
use super::frame::{Frame, Scene, Segment};

pub fn open(sink: &Sink, app_id: &str) -> anyhow::Result<rerun::RecordingStream> {
    let builder = rerun::RecordingStreamBuilder::new("shearband");
    let _ = app_id;
    match sink {
        Sink::File(path) => Ok(builder.save(path)?),
        _ => anyhow::bail!("not yet"),
    }
}
pub fn log_scene(_rec: &rerun::RecordingStream, _scene: &Scene) -> anyhow::Result<()> {
    Ok(())
}
pub fn log_segment(_rec: &rerun::RecordingStream, _segment: &Segment) -> anyhow::Result<()> {
    Ok(())
}
pub fn log_frame(_rec: &rerun::RecordingStream, _frame: &Frame, _segment: &Segment) -> anyhow::Result<()> {
    Ok(())
}
pub fn log_summary(_rec: &rerun::RecordingStream, _text: &str) -> anyhow::Result<()> {
    Ok(())
}
