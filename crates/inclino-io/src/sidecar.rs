//! The optional JSON sidecar of a log (`name.json` beside `name.csv` or `name.csv.gz`), as BROAD
//! has it: `movement_phases.index_ranges` gives the half-open sample index ranges that count for
//! evaluation. Other keys are kept as they are for the tools that write them (the simulator's
//! poses, the file's units).
use std::path::{Path, PathBuf};

/// A parsed sidecar.
#[derive(Debug, Clone, Default)]
pub struct Sidecar {
    /// Half-open `[start, end)` row-index ranges of the movement phases, if the sidecar has them.
    pub movement_index_ranges: Option<Vec<(u64, u64)>>,
    /// The whole JSON document.
    pub json: serde_json::Value,
}

/// Why a sidecar could not be used.
#[derive(Debug, thiserror::Error)]
pub enum SidecarError {
    /// Could not read the file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Not valid JSON.
    #[error("{path}: not valid JSON: {source}")]
    Json {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        source: serde_json::Error,
    },
    /// `movement_phases.index_ranges` is not a list of `[start, end]` pairs.
    #[error("{path}: `movement_phases.index_ranges` must be a list of [start, end] index pairs with start <= end")]
    BadRanges {
        /// The file.
        path: PathBuf,
    },
}

impl Sidecar {
    /// The sidecar's path for a log: `x.csv.gz` and `x.csv` → `x.json`.
    pub fn path_for(log: &Path) -> PathBuf {
        let name = log
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let stem = name
            .strip_suffix(".gz")
            .unwrap_or(&name)
            .strip_suffix(".csv")
            .unwrap_or(name.strip_suffix(".gz").unwrap_or(&name))
            .to_string();
        log.with_file_name(format!("{stem}.json"))
    }

    /// Load the sidecar of `log` if there is one (`Ok(None)` when the file does not exist).
    pub fn load_for(log: &Path) -> Result<Option<Self>, SidecarError> {
        let path = Self::path_for(log);
        if !path.exists() {
            return Ok(None);
        }
        Self::load(&path).map(Some)
    }

    /// Load a sidecar file.
    pub fn load(path: &Path) -> Result<Self, SidecarError> {
        let text = std::fs::read_to_string(path).map_err(|source| SidecarError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parse sidecar JSON text that is not in a file (a built-in recording).
    pub fn from_json_str(text: &str) -> Result<Self, SidecarError> {
        Self::parse(text, Path::new("<built-in sidecar>"))
    }

    fn parse(text: &str, path: &Path) -> Result<Self, SidecarError> {
        let json: serde_json::Value =
            serde_json::from_str(text).map_err(|source| SidecarError::Json {
                path: path.to_path_buf(),
                source,
            })?;
        let bad = || SidecarError::BadRanges {
            path: path.to_path_buf(),
        };
        // A `movement_phases` without `index_ranges` is a mistake, not "score everything".
        if json.get("movement_phases").is_some()
            && json.pointer("/movement_phases/index_ranges").is_none()
        {
            return Err(bad());
        }
        let movement_index_ranges = match json.pointer("/movement_phases/index_ranges") {
            None => None,
            Some(v) => {
                let list = v.as_array().ok_or_else(bad)?;
                let mut out = Vec::with_capacity(list.len());
                for pair in list {
                    let p = pair.as_array().filter(|p| p.len() == 2).ok_or_else(bad)?;
                    let (a, b) = (
                        p[0].as_u64().ok_or_else(bad)?,
                        p[1].as_u64().ok_or_else(bad)?,
                    );
                    if a > b {
                        return Err(bad());
                    }
                    out.push((a, b));
                }
                Some(out)
            }
        };
        Ok(Self {
            movement_index_ranges,
            json,
        })
    }

    /// True when row `index` lies in a movement phase (or the sidecar defines none).
    pub fn in_movement(&self, index: u64) -> bool {
        match &self.movement_index_ranges {
            None => true,
            Some(r) => r.iter().any(|&(a, b)| index >= a && index < b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecar_paths() {
        assert_eq!(
            Sidecar::path_for(Path::new("d/a.csv.gz")),
            PathBuf::from("d/a.json")
        );
        assert_eq!(
            Sidecar::path_for(Path::new("d/a.csv")),
            PathBuf::from("d/a.json")
        );
        assert_eq!(
            Sidecar::path_for(Path::new("a.log")),
            PathBuf::from("a.log.json")
        );
    }

    #[test]
    fn ranges_are_parsed_and_checked() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.json");
        std::fs::write(
            &p,
            r#"{"movement_phases":{"index_ranges":[[10,20],[30,40]]}}"#,
        )
        .unwrap();
        let s = Sidecar::load(&p).unwrap();
        assert!(s.in_movement(10) && !s.in_movement(20) && s.in_movement(39) && !s.in_movement(5));
        std::fs::write(&p, r#"{"movement_phases":{"index_ranges":[[20,10]]}}"#).unwrap();
        assert!(Sidecar::load(&p).is_err());
        std::fs::write(&p, r#"{"movement_phases":[[10,20]]}"#).unwrap();
        assert!(
            Sidecar::load(&p).is_err(),
            "movement phases of another shape"
        );
        std::fs::write(&p, "{ not json").unwrap();
        assert!(Sidecar::load(&p)
            .unwrap_err()
            .to_string()
            .contains("x.json"));
    }
}
