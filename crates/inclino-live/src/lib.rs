//! # inclino-live
//!
//! What the instrument shows and tells while it runs, beyond its servo dials: the cab's web
//! display ([`web_display`]: one self-contained page, live over Server-Sent Events, several
//! clients, none of which can slow the filter), the live outputs other software reads
//! ([`live_output`]: JSON lines and NMEA 0183 `XDR` over UDP or a serial line), all fed from one
//! [`snapshot::LiveSnapshot`] per update.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod cab;
pub mod live_output;
pub mod snapshot;
pub mod stamp_interval;
pub mod web_display;
