//! Filter parameters as data: each filter's `*Params` lists its tunable parameters once (name,
//! meaning with unit, range) and reads and sets them by name with a typed error. Front ends (the
//! CLI's `--param`, `--filter-config`, `inclino filters`, `tune`, the parameter tables in the docs)
//! take everything from here; the defaults are those of the type's `Default`.

/// One tunable parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// Its name, as `--param` and configuration files spell it (the unit is its suffix).
    pub name: &'static str,
    /// What it means, with its unit; `(inf: …)` says what an infinite value means, and only such
    /// a parameter takes one.
    pub doc: &'static str,
    /// The smallest value it takes.
    pub min: f64,
    /// The largest value it takes (exclusive where `below_max`).
    pub max: f64,
    /// Whether `max` itself is out of range.
    pub below_max: bool,
}

/// The largest finite value of any parameter without a range of its own (no gain, time or noise
/// of a filter comes near it; beyond it the arithmetic overflows).
pub const PARAM_MOST: f64 = 1e6;

impl Param {
    /// A parameter taking `0 ..= PARAM_MOST` (and infinity where its doc says what it means).
    pub const fn new(name: &'static str, doc: &'static str) -> Self {
        Self {
            name,
            doc,
            min: 0.0,
            max: PARAM_MOST,
            below_max: false,
        }
    }

    /// The same with another largest value (`below`: exclusive).
    pub const fn at_most(self, max: f64, below: bool) -> Self {
        Self {
            max,
            below_max: below,
            ..self
        }
    }

    /// Whether an infinite value means something for this parameter.
    pub fn takes_infinity(&self) -> bool {
        self.doc.contains("(inf:")
    }

    /// Check a value against the range.
    pub fn check(&self, value: f64) -> Result<f64, ParamError> {
        let name = self.name;
        if value.is_nan() || value < self.min {
            return Err(ParamError::BelowMin {
                name,
                value,
                min: self.min,
            });
        }
        if value.is_infinite() {
            return if self.takes_infinity() {
                Ok(value)
            } else {
                Err(ParamError::NotFinite { name, value })
            };
        }
        if value > self.max || (self.below_max && value == self.max) {
            return Err(ParamError::AboveMax {
                name,
                value,
                max: self.max,
                below: self.below_max,
            });
        }
        Ok(value)
    }
}

/// Why a parameter could not be set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamError {
    /// The filter has no parameter of that name.
    Unknown,
    /// Below the smallest value (or NaN).
    BelowMin {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The smallest it takes.
        min: f64,
    },
    /// Infinite where infinity means nothing.
    NotFinite {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
    },
    /// Above the largest value.
    AboveMax {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The largest it takes.
        max: f64,
        /// Whether `max` itself is out of range.
        below: bool,
    },
}

impl core::fmt::Display for ParamError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::Unknown => write!(f, "no such parameter"),
            Self::BelowMin { name, value, min } => {
                write!(f, "parameter `{name}` must be ≥ {min}, got {value}")
            }
            Self::NotFinite { name, value } => {
                write!(f, "parameter `{name}` must be a finite number, got {value}")
            }
            Self::AboveMax {
                name,
                value,
                max,
                below,
            } => {
                if below {
                    write!(f, "parameter `{name}` must be below {max}, got {value}")
                } else if max >= 1e5 {
                    write!(
                        f,
                        "parameter `{name}` must be at most {max:e}, got {value:e}"
                    )
                } else {
                    write!(f, "parameter `{name}` must be at most {max}, got {value}")
                }
            }
        }
    }
}

/// A filter's settings that can be read and set by parameter name.
pub trait ParamTable: Default {
    /// The parameters, in the order they are listed.
    const PARAMS: &'static [Param];

    /// The value of a parameter, `None` for an unknown name.
    fn get(&self, name: &str) -> Option<f64>;

    /// Set a parameter after checking it against its range.
    fn set(&mut self, name: &str, value: f64) -> Result<(), ParamError>;

    /// The parameter of that name.
    fn param(name: &str) -> Option<&'static Param> {
        Self::PARAMS.iter().find(|p| p.name == name)
    }

    /// A parameter's default.
    fn default_of(name: &str) -> Option<f64> {
        Self::default().get(name)
    }
}

/// Implements [`ParamTable`] for a `*Params` struct whose listed fields are `f64` (or `bool`,
/// read as 0/1), each a parameter of the same name.
#[macro_export]
macro_rules! param_table {
    ($ty:ty { $($field:ident $(as $kind:ident)? => $param:expr;)* }) => {
        impl $crate::param_table::ParamTable for $ty {
            const PARAMS: &'static [$crate::param_table::Param] = &[$($param),*];

            fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $(stringify!($field) => Some($crate::param_table!(@get self.$field $(, $kind)?)),)*
                    _ => None,
                }
            }

            fn set(&mut self, name: &str, value: f64) -> Result<(), $crate::param_table::ParamError> {
                let param = <Self as $crate::param_table::ParamTable>::param(name)
                    .ok_or($crate::param_table::ParamError::Unknown)?;
                let value = param.check(value)?;
                match name {
                    $(stringify!($field) => { $crate::param_table!(@set self.$field, value $(, $kind)?); })*
                    _ => return Err($crate::param_table::ParamError::Unknown),
                }
                Ok(())
            }
        }
    };
    (@get $e:expr) => { $e };
    (@get $e:expr, flag) => { if $e { 1.0 } else { 0.0 } };
    (@set $e:expr, $v:ident) => { $e = $v };
    (@set $e:expr, $v:ident, flag) => { $e = $v > 0.0 };
}
