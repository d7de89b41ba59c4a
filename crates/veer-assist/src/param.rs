//! Tunable parameters, each declared once: [`params!`](crate::params) turns one line per
//! field (its doc comment, type, default and plausible range) into the struct, its
//! `DEFAULT`, a [`Param`] table (`PARAMS`), the range check and access by name (`get`,
//! `set`), so that a scenario file's overlay, the bounds it is checked against and the
//! documentation's tables are read off the same declaration (DESIGN.md, "Why is each
//! parameter declared once?").
use crate::error::{ConfigError, Problem};

/// What a parameter holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A [`Real`](crate::Real) number.
    Real,
    /// A switch, `0` (off) or `1` (on) in [`Param`]'s numbers.
    Bool,
    /// A count (`u32`).
    Count,
}

/// One declared parameter.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// The field's name, and its key in its table of a scenario file (`front_m`).
    pub name: &'static str,
    /// The name [`ConfigError::Setting`] gives it (`lookahead.front_m`).
    pub field: &'static str,
    /// What it holds.
    pub kind: Kind,
    /// Smallest value accepted (a switch: 0).
    pub min: f64,
    /// Whether `min` itself is refused (the value must be above it).
    pub above_min: bool,
    /// Largest value accepted (a switch: 1).
    pub max: f64,
    /// The default (a switch: 0 or 1).
    pub default: f64,
    /// The field's doc comment, lines joined by `\n` (units and signs).
    pub doc: &'static str,
}

impl Param {
    /// Whether `v` is finite and in this parameter's range.
    pub fn admits(&self, v: f64) -> bool {
        self.check(v).is_ok()
    }

    /// The problem with `v`, if any: not finite, below the minimum (at or below it when
    /// `above_min`), above the maximum.
    ///
    /// # Errors
    /// The [`Problem`]: [`Problem::NonFinite`]; below a minimum of zero
    /// [`Problem::NotPositive`] or [`Problem::Negative`], below another [`Problem::TooSmall`];
    /// [`Problem::TooLarge`].
    pub fn check(&self, v: f64) -> Result<(), Problem> {
        if !v.is_finite() {
            return Err(Problem::NonFinite);
        }
        let low = if self.above_min {
            v <= self.min
        } else {
            v < self.min
        };
        if low {
            return Err(match (self.min == 0.0, self.above_min) {
                (true, true) => Problem::NotPositive,
                (true, false) => Problem::Negative,
                _ => Problem::TooSmall,
            });
        }
        if v > self.max {
            return Err(Problem::TooLarge);
        }
        Ok(())
    }
}

/// Checks each value against its parameter, naming the first at fault.
///
/// # Errors
/// [`ConfigError::Setting`] with the parameter's `field`.
pub fn check_all(params: &[Param], values: impl Iterator<Item = f64>) -> Result<(), ConfigError> {
    for (p, v) in params.iter().zip(values) {
        p.check(v).map_err(|problem| ConfigError::Setting {
            field: p.field,
            problem,
        })?;
    }
    Ok(())
}

/// A struct declared by [`params!`](crate::params), for code that works on any of them (a
/// file's overlay, a table of docs).
pub trait Params: Copy + Default {
    /// Every parameter, in declaration order.
    const PARAMS: &'static [Param];
    /// The value of parameter `name` as `f64`, or `None` if there is none.
    fn get(&self, name: &str) -> Option<f64>;
    /// Sets parameter `name` to `value`, unchecked for range.
    ///
    /// # Errors
    /// As the struct's own `set`.
    fn set(&mut self, name: &str, value: f64) -> Result<(), SetError>;
    /// Every field in its declared range.
    ///
    /// # Errors
    /// As the struct's own `check_params`.
    fn check_params(&self) -> Result<(), ConfigError>;
}

/// Why [`set`](Param) refused a value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SetError {
    /// The struct has no parameter of this name.
    Unknown,
    /// A switch given something other than 0 or 1, or a count something other than a
    /// whole number in `u32`'s range.
    WrongKind(Kind),
}

impl core::fmt::Display for SetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            SetError::Unknown => "is not a parameter of this table",
            SetError::WrongKind(Kind::Bool) => "must be true or false",
            SetError::WrongKind(Kind::Count) => "must be a whole number",
            SetError::WrongKind(Kind::Real) => "must be a number",
        })
    }
}

impl core::error::Error for SetError {}

/// The value of a `Kind` token, for [`params!`](crate::params).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_kind {
    (Real) => {
        $crate::param::Kind::Real
    };
    (bool) => {
        $crate::param::Kind::Bool
    };
    (u32) => {
        $crate::param::Kind::Count
    };
}

/// A field's value as `f64`, for [`params!`](crate::params).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_get {
    (Real, $v:expr) => {
        $v as f64
    };
    (bool, $v:expr) => {
        if $v { 1.0 } else { 0.0 }
    };
    (u32, $v:expr) => {
        $v as f64
    };
}

/// An `f64` as a field's value, or `None`, for [`params!`](crate::params).
#[doc(hidden)]
#[macro_export]
macro_rules! __param_from {
    (Real, $v:expr) => {
        Some($v as $crate::Real)
    };
    (bool, $v:expr) => {{
        let v: f64 = $v;
        if v == 0.0 {
            Some(false)
        } else if v == 1.0 {
            Some(true)
        } else {
            None
        }
    }};
    (u32, $v:expr) => {{
        let v: f64 = $v;
        if v >= 0.0 && v <= u32::MAX as f64 && v == (v as u32) as f64 {
            Some(v as u32)
        } else {
            None
        }
    }};
}

/// Whether a lower bound's word (`above` or `from`) excludes the bound.
#[doc(hidden)]
#[macro_export]
macro_rules! __param_open {
    (above) => {
        true
    };
    (from) => {
        false
    };
}

/// Declares a struct of tunable parameters once. Each field is written as
///
/// ```text
/// /// Doc comment: meaning, units, signs, why the default.
/// pub name: Real = DEFAULT => [above MIN, MAX],
/// ```
///
/// with `above` (the value must exceed `MIN`) or `from` (`MIN` included) and type `Real`,
/// `bool` (range `[from 0.0, 1.0]`) or `u32`. The struct's own attributes and doc pass
/// through; `field_prefix` is what [`ConfigError::Setting`] puts before a field's name.
/// After the braces, an optional `and { ... }`, each field a doc comment and
/// `pub name: Type = DEFAULT,`, declares fields that are not parameters (nested tables, choices): they are in the struct and its
/// `DEFAULT`, and in none of the rest.
/// Generated: the struct, `Default`, and in an `impl`:
/// - `pub const DEFAULT: Self`;
/// - `pub const PARAMS: &'static [Param]`, in declaration order;
/// - `pub fn check_params(&self) -> Result<(), ConfigError>`: every field finite and in
///   its range (relations between fields are the struct's own `validate`);
/// - `pub fn get(&self, name) -> Option<f64>`, `pub fn set(&mut self, name, f64)`.
#[macro_export]
macro_rules! params {
    (
        $(#[$sattr:meta])*
        $svis:vis struct $name:ident in $prefix:literal {
            $(
                $(#[doc = $doc:literal])*
                $fvis:vis $field:ident : $ty:ident = $default:expr => [$lo:ident $min:expr, $max:expr]
            ),* $(,)?
        }
        $(
            and {
                $(
                    $(#[doc = $xdoc:literal])*
                    $xvis:vis $xfield:ident : $xty:ty = $xdefault:expr
                ),* $(,)?
            }
        )?
    ) => {
        $(#[$sattr])*
        $svis struct $name {
            $(
                $(#[doc = $doc])*
                $fvis $field: $ty,
            )*
            $($(
                $(#[doc = $xdoc])*
                $xvis $xfield: $xty,
            )*)?
        }

        impl $name {
            /// The defaults, as `Default` gives them, for `const` configuration.
            pub const DEFAULT: $name = $name {
                $($field: $default,)*
                $($($xfield: $xdefault,)*)?
            };

            /// Every parameter, in declaration order: name, range, default, doc.
            pub const PARAMS: &'static [$crate::param::Param] = &[
                $($crate::param::Param {
                    name: stringify!($field),
                    field: concat!($prefix, stringify!($field)),
                    kind: $crate::__param_kind!($ty),
                    min: $min,
                    above_min: $crate::__param_open!($lo),
                    max: $max,
                    default: $crate::__param_get!($ty, $name::DEFAULT.$field),
                    doc: concat!($($doc, "\n",)*),
                },)*
            ];

            /// Checks every field against its declared range: finite, not below the
            /// minimum (not at it where it is excluded), not above the maximum.
            ///
            /// # Errors
            /// [`ConfigError::Setting`](crate::ConfigError::Setting) naming the first field
            /// at fault.
            pub fn check_params(&self) -> Result<(), $crate::ConfigError> {
                $crate::param::check_all(
                    Self::PARAMS,
                    [$($crate::__param_get!($ty, self.$field),)*].into_iter(),
                )
            }

            /// The value of parameter `name` as `f64` (a switch: 0 or 1), or `None` if
            /// there is no such parameter.
            pub fn get(&self, name: &str) -> Option<f64> {
                match name {
                    $(stringify!($field) => Some($crate::__param_get!($ty, self.$field)),)*
                    _ => None,
                }
            }

            /// Sets parameter `name` to `value` (a switch: 0 or 1). The range is not
            /// checked here: [`check_params`](Self::check_params) does.
            ///
            /// # Errors
            /// [`SetError::Unknown`](crate::param::SetError::Unknown) for a name the struct
            /// lacks; [`SetError::WrongKind`](crate::param::SetError::WrongKind) for a
            /// value its type cannot hold.
            pub fn set(&mut self, name: &str, value: f64) -> Result<(), $crate::param::SetError> {
                match name {
                    $(stringify!($field) => {
                        self.$field = $crate::__param_from!($ty, value).ok_or(
                            $crate::param::SetError::WrongKind($crate::__param_kind!($ty)),
                        )?;
                        Ok(())
                    })*
                    _ => Err($crate::param::SetError::Unknown),
                }
            }
        }

        impl Default for $name {
            fn default() -> Self {
                $name::DEFAULT
            }
        }

        impl $crate::param::Params for $name {
            const PARAMS: &'static [$crate::param::Param] = $name::PARAMS;
            fn get(&self, name: &str) -> Option<f64> {
                $name::get(self, name)
            }
            fn set(&mut self, name: &str, value: f64) -> Result<(), $crate::param::SetError> {
                $name::set(self, name, value)
            }
            fn check_params(&self) -> Result<(), $crate::ConfigError> {
                $name::check_params(self)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::params! {
        /// A test struct.
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct Demo in "demo." {
            /// A length, m.
            pub a_m: Real = 0.5 => [above 0.0, 2.0],
            /// A switch.
            pub on: bool = true => [from 0.0, 1.0],
            /// A count.
            pub n: u32 = 3 => [from 1.0, 8.0],
        }
    }
    use crate::Real;

    #[test]
    fn one_declaration_gives_defaults_ranges_and_access_by_name() {
        let mut d = Demo::DEFAULT;
        assert_eq!(Demo::PARAMS.len(), 3);
        assert_eq!(Demo::PARAMS[0].field, "demo.a_m");
        assert_eq!(Demo::PARAMS[0].doc, " A length, m.\n");
        assert_eq!(Demo::PARAMS[1].default, 1.0);
        assert_eq!(Demo::PARAMS[2].kind, Kind::Count);
        assert_eq!(d.get("n"), Some(3.0));
        assert_eq!(d.check_params(), Ok(()));
        d.set("a_m", 0.0).unwrap();
        assert_eq!(
            d.check_params(),
            Err(ConfigError::Setting {
                field: "demo.a_m",
                problem: Problem::NotPositive
            })
        );
        d.set("a_m", 3.0).unwrap();
        assert_eq!(
            d.check_params().unwrap_err(),
            ConfigError::Setting {
                field: "demo.a_m",
                problem: Problem::TooLarge
            }
        );
        d.set("a_m", 1.0).unwrap();
        d.set("n", 0.0).unwrap();
        assert_eq!(
            d.check_params().unwrap_err(),
            ConfigError::Setting {
                field: "demo.n",
                problem: Problem::TooSmall
            }
        );
        assert_eq!(d.set("n", 2.5), Err(SetError::WrongKind(Kind::Count)));
        assert_eq!(d.set("on", 0.5), Err(SetError::WrongKind(Kind::Bool)));
        d.set("on", 0.0).unwrap();
        assert!(!d.on);
        assert_eq!(d.set("b_m", 1.0), Err(SetError::Unknown));
        assert_eq!(d.get("b_m"), None);
    }
}
