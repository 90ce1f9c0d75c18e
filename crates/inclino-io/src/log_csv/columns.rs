//! The header: which column holds what, and the excerpt an error quotes.

pub(super) struct Columns {
    pub(super) t: usize,
    pub(super) sensors: [usize; 6],
    pub(super) truth: Option<[usize; 4]>,
    pub(super) speed: Option<usize>,
    pub(super) temp: Option<usize>,
    pub(super) count: usize,
}

/// Where a parsed field goes in a record's values: `t`, the six sensors, the truth, the speed,
/// the temperature.
pub(super) const SLOT_T: usize = 0;

pub(super) const SLOT_SENSORS: usize = 1;

pub(super) const SLOT_TRUTH: usize = 7;

pub(super) const SLOT_SPEED: usize = 11;

pub(super) const SLOT_TEMP: usize = 12;

pub(super) const SLOTS: usize = 13;

/// Whether a slot's column is optional (truth, speed, temperature): an empty field there is NaN,
/// "not known on this row".
pub(super) fn is_optional(slot: usize) -> bool {
    slot >= SLOT_TRUTH
}

/// A column no record value needs.
pub(super) const SKIP: u8 = u8::MAX;

impl Columns {
    /// Each wanted column with its slot.
    pub(super) fn wanted(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let sensors = self.sensors.iter().enumerate();
        let truth = self.truth.iter().flat_map(|q| q.iter().enumerate());
        std::iter::once((self.t, SLOT_T))
            .chain(sensors.map(|(i, &c)| (c, SLOT_SENSORS + i)))
            .chain(truth.map(|(i, &c)| (c, SLOT_TRUTH + i)))
            .chain(self.speed.map(|c| (c, SLOT_SPEED)))
            .chain(self.temp.map(|c| (c, SLOT_TEMP)))
    }

    /// The last column with a slot.
    pub(super) fn last_wanted(&self) -> usize {
        self.wanted().map(|(column, _)| column).max().unwrap_or(0)
    }

    /// The slot of every column (or [`SKIP`]), for the one-pass fast path.
    pub(super) fn slot_table(&self) -> Vec<u8> {
        let mut table = vec![SKIP; self.count];
        for (column, slot) in self.wanted() {
            if let Some(entry) = table.get_mut(column) {
                *entry = slot as u8;
            }
        }
        table
    }
}

/// A field without surrounding spaces and double quotes.
pub(super) fn unquote(bytes: &[u8]) -> &[u8] {
    let b = bytes.trim_ascii();
    match b {
        [b'"', inner @ .., b'"'] => inner.trim_ascii(),
        _ => b,
    }
}

/// A header as an error message shows it: at most 200 characters, control characters escaped
/// (a binary file's "header" can be a megabyte of bytes).
pub(super) fn header_excerpt(header: &str) -> String {
    let mut out: String = header
        .chars()
        .take(200)
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    if header.chars().count() > 200 {
        out.push('…');
    }
    out
}
