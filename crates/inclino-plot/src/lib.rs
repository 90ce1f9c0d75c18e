//! # inclino-plot
//!
//! Pictures a person reads: line and bar charts (SVG, or PNG with the embedded DejaVu Sans, so no
//! fonts are needed on the machine that draws them), and printable dial faces that match the
//! servo mapping. Written through `inclino-io`'s outputs, which never leave a half-written file.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod chart;
pub mod dial_face;

pub use chart::{BarChart, LineChart, PlotError, Series};
