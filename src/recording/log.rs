//! Rerun logging of scenes, segments and frames (placeholder, being written).
