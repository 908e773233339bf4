//! Colours and widths (placeholder, being written).
