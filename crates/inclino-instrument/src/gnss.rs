//! A GNSS receiver's speed, one fix per sample at most.
use std::path::Path;

use inclino_io::gnss_serial::{GnssEvent, GnssSpeedReader};

/// The newest speed fix the receiver handed over since the last sample, m/s; its line's losses
/// and returns go to `notice` on the way.
pub fn gnss_fix(g: &mut GnssSpeedReader, path: &Path, notice: &mut dyn FnMut(&str)) -> Option<f64> {
    let mut newest = None;
    for event in g.poll() {
        match event {
            GnssEvent::Fix { speed_m_s, .. } => newest = Some(speed_m_s),
            GnssEvent::Lost(why) => notice(&format!(
                "{}: GNSS line lost ({why}); reconnecting with back-off, no speed meanwhile",
                path.display()
            )),
            GnssEvent::Reconnected => notice(&format!("{}: GNSS line back", path.display())),
        }
    }
    newest
}
