//! Scalars across the boundary: real numbers and integers read with errors that name the
//! argument, and floats written as Python writes them.
//!
//! A real number is a Python `float` or `int`, a numpy float or integer scalar (any byte
//! order), a 0-d array of those, or any object with `__float__` (`Fraction`, `Decimal`). A
//! `bool`, a complex number (Python's or numpy's, which `float()` would silently truncate) or
//! anything else is a `TypeError`; an `int` beyond the range of doubles is a `SpringsatError`.

use pyo3::exceptions::PyTypeError;
use pyo3::intern;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyComplex, PyFloat, PyInt, PyString};

use crate::errors::{CoreError, invalid_setting};

/// Why an argument is not a real number, kept until its name is known.
#[derive(Debug, Clone)]
enum NotReal {
    /// Not a real number at all: a description of what it is (`"complex128"`, `"bool"`).
    Type(String),
    /// An `int` that no double holds, of this sign.
    Overflow { negative: bool },
}

/// A real-number argument as extracted by pyo3: its value, or why it is not one. Extraction
/// never fails; [`Real::parameter`] and [`Real::setting`] raise the error with the
/// argument's name, which pyo3 cannot put into the message itself.
#[derive(Debug, Clone)]
pub struct Real(Result<f64, NotReal>);

impl From<f64> for Real {
    fn from(value: f64) -> Self {
        Self(Ok(value))
    }
}

impl Real {
    /// The value of a physical parameter or coordinate named `name` (`k`, `r1`, `omega`);
    /// an overflowing int is an `InvalidParameterError`.
    pub fn parameter(&self, name: &'static str) -> PyResult<f64> {
        match &self.0 {
            Ok(value) => Ok(*value),
            Err(NotReal::Overflow { negative }) => {
                Err(CoreError(springsat::Error::InvalidParameter {
                    name,
                    value: if *negative {
                        f64::NEG_INFINITY
                    } else {
                        f64::INFINITY
                    },
                    rule: OVERFLOW_RULE,
                })
                .into())
            }
            Err(NotReal::Type(what)) => Err(not_real(name, what)),
        }
    }

    /// The value of a setting named `name` (`rtol`, `dt`, `t_span`); an overflowing int is an
    /// `InvalidSettingError`.
    pub fn setting(&self, name: &'static str) -> PyResult<f64> {
        match &self.0 {
            Ok(value) => Ok(*value),
            Err(NotReal::Overflow { .. }) => Err(invalid_setting(name, OVERFLOW_RULE)),
            Err(NotReal::Type(what)) => Err(not_real(name, what)),
        }
    }
}

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        Ok(Self(read_real(&obj)))
    }
}

/// The rule an int too large for a double breaks.
const OVERFLOW_RULE: &str = "an int beyond the range of doubles (magnitude above 1.8e308)";

/// The TypeError of an argument that is not a real number.
fn not_real(name: &str, what: &str) -> PyErr {
    PyTypeError::new_err(format!(
        "`{name}` must be a real number (a float or an int); got {what}"
    ))
}

/// The name of `obj`'s type as Python users write it (`float`, `numpy.complex128`).
pub fn type_name(obj: &Bound<'_, PyAny>) -> String {
    let kind = obj.get_type();
    let name = kind
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    match kind.module() {
        Ok(module) if module != "builtins" => format!("{module}.{name}"),
        _ => name,
    }
}

fn read_real(obj: &Bound<'_, PyAny>) -> Result<f64, NotReal> {
    if obj.is_instance_of::<PyBool>() {
        return Err(NotReal::Type("bool".to_string()));
    }
    if let Ok(float) = obj.cast::<PyFloat>() {
        // Python floats and numpy.float64, a subclass of float.
        return Ok(float.value());
    }
    if obj.is_instance_of::<PyInt>() {
        return int_value(obj);
    }
    if obj.is_instance_of::<PyComplex>() || obj.is_instance_of::<PyString>() {
        return Err(NotReal::Type(type_name(obj)));
    }
    // numpy scalars and arrays, and anything else that carries a dtype.
    if let Ok(dtype) = obj.getattr(intern!(obj.py(), "dtype"))
        && let Ok(kind) = dtype.getattr(intern!(obj.py(), "kind"))
        && let Ok(kind) = kind.extract::<String>()
    {
        let shape: Vec<usize> = obj
            .getattr(intern!(obj.py(), "shape"))
            .and_then(|s| s.extract())
            .unwrap_or_default();
        let what = || {
            let dtype = dtype
                .str()
                .map_or_else(|_| "?".to_string(), |s| s.to_string());
            if shape.is_empty() {
                format!("{} of dtype {dtype}", type_name(obj))
            } else {
                format!(
                    "{} of shape {} (dtype {dtype})",
                    type_name(obj),
                    crate::arrays::shape_text(&shape)
                )
            }
        };
        if !shape.is_empty() {
            return Err(NotReal::Type(what()));
        }
        return match kind.as_str() {
            "f" | "i" | "u" => obj.extract::<f64>().map_err(|_| NotReal::Type(what())),
            // A numpy scalar's type names its dtype already (numpy.complex128, numpy.bool).
            _ if obj.is_instance_of::<numpy::PyUntypedArray>() => Err(NotReal::Type(what())),
            _ => Err(NotReal::Type(type_name(obj))),
        };
    }
    obj.extract::<f64>()
        .map_err(|_| NotReal::Type(type_name(obj)))
}

fn int_value(obj: &Bound<'_, PyAny>) -> Result<f64, NotReal> {
    match obj.extract::<f64>() {
        Ok(value) => Ok(value),
        Err(_) => Err(NotReal::Overflow {
            negative: obj.lt(0).unwrap_or(false),
        }),
    }
}

/// An integer setting named `name` (`order`, `max_steps`): a Python or numpy int (not a
/// bool), as `i128`; a larger one is an `InvalidSettingError` stating `rule`, anything else
/// a `TypeError`.
pub fn integer(obj: &Bound<'_, PyAny>, name: &'static str, rule: &str) -> PyResult<i128> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "`{name}` must be an int; got bool"
        )));
    }
    match obj.extract::<i128>() {
        Ok(n) => Ok(n),
        Err(_) if obj.is_instance_of::<PyInt>() => {
            let bits = obj
                .call_method0(intern!(obj.py(), "bit_length"))
                .and_then(|b| b.extract::<u64>())
                .unwrap_or(u64::MAX);
            Err(invalid_setting(
                name,
                format!("an int of {bits} bits; {rule}"),
            ))
        }
        Err(_) => Err(PyTypeError::new_err(format!(
            "`{name}` must be an int; got {}",
            type_name(obj)
        ))),
    }
}

/// `value` as Python's `repr(float)` writes it: the shortest digits that read back to the
/// same double, in fixed notation for exponents -4 to 15 (`0.0001`, `7000002.0`) and in
/// scientific notation otherwise (`1e-05`, `1e+16`, `-2.5e+300`); `nan`, `inf`, `-inf`.
pub fn float_repr(value: f64) -> String {
    if value.is_nan() {
        return "nan".to_string();
    }
    if value.is_infinite() {
        return if value > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    let sign = if value.is_sign_negative() { "-" } else { "" };
    if value == 0.0 {
        return format!("{sign}0.0");
    }
    let (mantissa, exponent) = shortest_digits(value.abs());
    let digits: String = mantissa.chars().filter(|c| *c != '.').collect();
    let digits = match digits.trim_end_matches('0') {
        "" => "0".to_string(),
        trimmed => trimmed.to_string(),
    };
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let body = if (-4..16).contains(&exponent) {
        if exponent >= 0 {
            let whole = exponent as usize + 1;
            if digits.len() <= whole {
                format!("{digits}{}.0", "0".repeat(whole - digits.len()))
            } else {
                format!("{}.{}", &digits[..whole], &digits[whole..])
            }
        } else {
            format!("0.{}{digits}", "0".repeat((-exponent - 1) as usize))
        }
    } else {
        let mantissa = if digits.len() == 1 {
            digits
        } else {
            format!("{}.{}", &digits[..1], &digits[1..])
        };
        let exponent_sign = if exponent < 0 { '-' } else { '+' };
        format!("{mantissa}e{exponent_sign}{:02}", exponent.abs())
    };
    format!("{sign}{body}")
}

/// The decimal mantissa and exponent of the shortest digits that read back to `value` (> 0),
/// choosing among several of that length the nearest to `value`, ties to even, as CPython's
/// repr does (Rust's shortest form may pick the other one of a tie).
fn shortest_digits(value: f64) -> (String, String) {
    let shortest = format!("{value:e}");
    let count = shortest.split_once('e').map_or(shortest.len(), |(m, _)| {
        m.chars().filter(char::is_ascii_digit).count()
    });
    // The correctly rounded `count`-digit form (exact arithmetic, ties to even) is the
    // nearest; it reads back to `value` unless `value` is a power of two whose lower
    // neighbour is closer, where the shortest form is the only one.
    let nearest = format!("{value:.prec$e}", prec = count.saturating_sub(1));
    let chosen = if nearest.parse::<f64>() == Ok(value) {
        nearest
    } else {
        shortest
    };
    let (mantissa, exponent) = chosen.split_once('e').unwrap_or((chosen.as_str(), "0"));
    (mantissa.to_string(), exponent.to_string())
}

/// A string the user gave, quoted for a message as Python's repr does: at most its first 24
/// characters (then `...`), so that a message stays short whatever was passed.
pub fn quoted(text: &str) -> String {
    const SHOWN: usize = 24;
    match text.char_indices().nth(SHOWN) {
        Some((cut, _)) => format!("{}...", str_repr(&text[..cut])),
        None => str_repr(text),
    }
}

/// `text` as Python's `repr(str)` writes a plain name or message: in single quotes (double
/// quotes when it holds a single quote and no double quote), backslashes and the quote
/// escaped, control characters as `\n`, `\t`, `\r` or `\xNN`.
pub fn str_repr(text: &str) -> String {
    let quote = if text.contains('\'') && !text.contains('"') {
        '"'
    } else {
        '\''
    };
    let mut out = String::with_capacity(text.len() + 2);
    out.push(quote);
    for c in text.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\t' => out.push_str("\\t"),
            '\r' => out.push_str("\\r"),
            c if c == quote => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 || c as u32 == 0x7f => {
                out.push_str(&format!("\\x{:02x}", c as u32));
            }
            c => out.push(c),
        }
    }
    out.push(quote);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn float_repr_is_pythons() {
        // Each pair: a double and what CPython's repr() prints for it.
        let cases = [
            (0.0, "0.0"),
            (-0.0, "-0.0"),
            (1.0, "1.0"),
            (0.1, "0.1"),
            (7000002.0, "7000002.0"),
            (1e15, "1000000000000000.0"),
            (1e16, "1e+16"),
            (1.2345e16, "1.2345e+16"),
            (0.0001, "0.0001"),
            (0.00012, "0.00012"),
            (1e-5, "1e-05"),
            (-2.5e300, "-2.5e+300"),
            (1e308, "1e+308"),
            (5e-324, "5e-324"),
            (f64::MAX, "1.7976931348623157e+308"),
            (0.07, "0.07"),
            (3.986005e14, "398600500000000.0"),
            (123456789012345.6, "123456789012345.6"),
            (1.0 / 3.0, "0.3333333333333333"),
            (f64::NAN, "nan"),
            (f64::NEG_INFINITY, "-inf"),
            // A tie between two 16-digit forms that both read back: Python takes the even.
            (2f64.powi(49) + 0.25, "562949953421312.2"),
        ];
        for (value, expected) in cases {
            assert_eq!(float_repr(value), expected, "{value:e}");
        }
    }

    #[test]
    fn str_repr_is_pythons() {
        assert_eq!(str_repr("physical"), "'physical'");
        assert_eq!(str_repr("it's"), "\"it's\"");
        assert_eq!(str_repr("a'b\"c"), "'a\\'b\"c'");
        assert_eq!(str_repr("x\ny\\"), "'x\\ny\\\\'");
        assert_eq!(
            quoted(&"ab".repeat(30)),
            format!("'{}'...", "ab".repeat(12))
        );
        assert_eq!(quoted("rk4"), "'rk4'");
    }
}
