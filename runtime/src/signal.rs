//! Input signals: the time courses that drive a model's control inputs.
//!
//! Text forms (what `cellc simulate --input NAME=SIGNAL` takes), times in s:
//! - `2.5` or `const(2.5)` — constant
//! - `step(t0, v)` — 0 before `t0`, `v` from `t0` on
//! - `ramp(t0, t1, v)` — 0 before `t0`, linear to `v` at `t1`, then `v`
//! - `pulse(period, width, v[, delay])` — `v` during `width` of every `period`
//! - `sine(amp, freq_hz, phase[, offset])` — `amp·sin(2π·freq·t + phase) + offset` (a CPG)
//! - `sma(F, t_on[, t_off])` — SMA activation `F/(1 + exp(-5(t - t_on) + 6))`, and after
//!   `t_off` the release `F·(1 − 1/(1 + exp(-5(t - t_off) + 6)))` (thesis §6.2.3)
//! - `table(file.csv[, column])` — piecewise linear through the rows of a CSV file (first
//!   column time, then values; a header line is skipped), held constant outside
//! - `broadcast(p, rate_hz, seed[, v])` — every `1/rate` s the input is redrawn: `v` with
//!   probability `p`, else 0; reproducible for a seed, independent between inputs
//!
//! Evaluating a signal never allocates.

use cellarray_kernel::plural;
use std::f64::consts::PI;

#[derive(Clone, Debug, PartialEq)]
pub enum Signal {
    Const(f64),
    Step {
        t0: f64,
        v: f64,
    },
    Ramp {
        t0: f64,
        t1: f64,
        v: f64,
    },
    Pulse {
        period: f64,
        width: f64,
        v: f64,
        delay: f64,
    },
    Sine {
        amp: f64,
        freq: f64,
        phase: f64,
        offset: f64,
    },
    Sma {
        f: f64,
        t_on: f64,
        t_off: f64,
    },
    Table {
        t: Vec<f64>,
        v: Vec<f64>,
    },
    /// Piecewise constant: `v[k]` from `t[k]` until the next time (`v[0]` before `t[0]`).
    Steps {
        t: Vec<f64>,
        v: Vec<f64>,
    },
    Broadcast {
        p: f64,
        rate: f64,
        seed: u64,
        v: f64,
        stream: u64,
    },
}

/// A signal text that does not parse: the message and the byte offset it is about.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalError {
    pub message: String,
    pub at: usize,
}

impl std::fmt::Display for SignalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl SignalError {
    /// The error shown against its text: `bad signal for WHAT: message`, the text, a caret
    /// under the place, and the forms.
    pub fn explain(&self, what: &str, text: &str) -> String {
        format!(
            "bad signal for {what}: {}\n  {text}\n  {}^\n  = help: the forms are {FORMS}",
            self.message,
            " ".repeat(self.at.min(text.len()))
        )
    }
}

/// The signal forms, for help texts.
pub const FORMS: &str = "2.5 | const(v) | step(t0, v) | ramp(t0, t1, v) | pulse(period, width, v[, delay]) | sine(amp, freq_hz, phase[, offset]) | sma(F, t_on[, t_off]) | table(file.csv[, column]) | steps(t0: v0, t1: v1, …) | steps(file.csv[, column]) | broadcast(p, rate_hz, seed[, v])";

fn splitmix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Signal {
    /// The value at time `t`.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Signal::Const(v) => *v,
            Signal::Step { t0, v } => {
                if t >= *t0 {
                    *v
                } else {
                    0.0
                }
            }
            Signal::Ramp { t0, t1, v } => {
                if t <= *t0 {
                    0.0
                } else if t >= *t1 {
                    *v
                } else {
                    v * (t - t0) / (t1 - t0)
                }
            }
            Signal::Pulse {
                period,
                width,
                v,
                delay,
            } => {
                if t < *delay {
                    return 0.0;
                }
                let phase = (t - delay).rem_euclid(*period);
                if phase < *width {
                    *v
                } else {
                    0.0
                }
            }
            Signal::Sine {
                amp,
                freq,
                phase,
                offset,
            } => amp * (2.0 * PI * freq * t + phase).sin() + offset,
            Signal::Sma { f, t_on, t_off } => {
                if t < *t_off {
                    f / (1.0 + (-5.0 * (t - t_on) + 6.0).exp())
                } else {
                    f * (1.0 - 1.0 / (1.0 + (-5.0 * (t - t_off) + 6.0).exp()))
                }
            }
            Signal::Steps { t: ts, v } => {
                let k = ts.partition_point(|&x| x <= t);
                v[k.saturating_sub(1)]
            }
            Signal::Table { t: ts, v } => {
                let k = ts.partition_point(|&x| x <= t);
                if k == 0 {
                    v[0]
                } else if k == ts.len() {
                    v[ts.len() - 1]
                } else {
                    let (t0, t1) = (ts[k - 1], ts[k]);
                    v[k - 1] + (v[k] - v[k - 1]) * (t - t0) / (t1 - t0)
                }
            }
            Signal::Broadcast {
                p,
                rate,
                seed,
                v,
                stream,
            } => {
                if t < 0.0 {
                    return 0.0;
                }
                let k = (t * rate).floor() as u64;
                let h = splitmix(splitmix(seed ^ splitmix(*stream)) ^ k);
                let r = (h >> 11) as f64 / (1u64 << 53) as f64;
                if r < *p {
                    *v
                } else {
                    0.0
                }
            }
        }
    }

    /// Give a broadcast signal its own random stream (e.g. the input's index), so inputs
    /// sharing a seed switch independently.
    pub fn with_stream(mut self, s: u64) -> Signal {
        if let Signal::Broadcast { stream, .. } = &mut self {
            *stream = s;
        }
        self
    }

    /// Parse the text form (see the module docs). `table` files are read relative to the
    /// current directory.
    pub fn parse(text: &str) -> Result<Signal, SignalError> {
        let s = text.trim();
        let lead = text.len() - text.trim_start().len();
        if s.is_empty() {
            return Err(err("empty signal".into(), 0));
        }
        if let Ok(v) = s.parse::<f64>() {
            return literal(s, v, lead).map(Signal::Const);
        }
        Call::split(s, lead)?.build()
    }
}

/// A `SignalError` with this message at this byte offset.
fn err(message: String, at: usize) -> SignalError {
    SignalError { message, at }
}

/// A signal call `name(arg, …)` split into its name and arguments, each argument with the
/// byte offset (in the original text) where it starts.
struct Call<'a> {
    name: &'a str,
    args: Vec<(&'a str, usize)>,
    /// Where the trimmed text starts: errors about the whole call point here.
    lead: usize,
}

impl<'a> Call<'a> {
    /// Split the trimmed text `s` (starting at byte `lead`) into a name and arguments.
    fn split(s: &'a str, lead: usize) -> Result<Call<'a>, SignalError> {
        let Some(open) = s.find('(') else {
            return Err(err(
                format!("`{s}` is neither a number nor a signal like `step(0.1, 1)`"),
                lead,
            ));
        };
        if !s.ends_with(')') {
            return Err(err("missing `)` at the end".into(), lead + s.len()));
        }
        let name = s[..open].trim();
        let inner = &s[open + 1..s.len() - 1];
        let base = lead + open + 1;
        // split arguments, remembering where each starts
        let mut args: Vec<(&str, usize)> = Vec::new();
        let mut start = 0;
        for (i, c) in inner.char_indices() {
            if c == ',' {
                args.push((&inner[start..i], base + start));
                start = i + 1;
            }
        }
        if !inner.trim().is_empty() || start > 0 {
            args.push((&inner[start..], base + start));
        }
        Ok(Call { name, args, lead })
    }

    /// Argument `k` as a finite number.
    fn num(&self, k: usize) -> Result<f64, SignalError> {
        let (a, at) = self.args[k];
        let t = a.trim();
        let at = at + (a.len() - a.trim_start().len());
        match t.parse::<f64>() {
            Ok(v) => literal(t, v, at),
            Err(_) => Err(err(format!("`{t}` is not a number"), at)),
        }
    }

    /// Check that the call has `lo..=hi` arguments; `form` is an example for the message.
    fn arity(&self, lo: usize, hi: usize, form: &str) -> Result<(), SignalError> {
        let (name, n) = (self.name, self.args.len());
        if n < lo || n > hi {
            Err(err(
                format!(
                    "`{name}` takes {}, as in `{form}`; got {} argument{}",
                    if lo == hi {
                        format!("{lo} arguments")
                    } else {
                        format!("{lo} to {hi} arguments")
                    },
                    n,
                    plural(n)
                ),
                self.lead,
            ))
        } else {
            Ok(())
        }
    }

    /// Optional argument `k` as a number, `d` when it is absent.
    fn opt(&self, k: usize, d: f64) -> Result<f64, SignalError> {
        if k < self.args.len() {
            self.num(k)
        } else {
            Ok(d)
        }
    }

    /// `v` (argument `k`, called `what` in the message) if it is positive.
    fn positive(&self, v: f64, k: usize, what: &str) -> Result<f64, SignalError> {
        if v > 0.0 {
            Ok(v)
        } else {
            Err(err(
                format!("{what} must be positive, not {v}"),
                self.args[k].1,
            ))
        }
    }

    /// The signal this call names, its arguments checked.
    fn build(&self) -> Result<Signal, SignalError> {
        Ok(match self.name {
            "const" => {
                self.arity(1, 1, "const(2.5)")?;
                Signal::Const(self.num(0)?)
            }
            "step" => {
                self.arity(2, 2, "step(0.1, 11.1)")?;
                Signal::Step {
                    t0: self.num(0)?,
                    v: self.num(1)?,
                }
            }
            "ramp" => self.ramp()?,
            "pulse" => self.pulse()?,
            "sine" => {
                self.arity(3, 4, "sine(0.1, 2.0, 0)")?;
                Signal::Sine {
                    amp: self.num(0)?,
                    freq: self.num(1)?,
                    phase: self.num(2)?,
                    offset: self.opt(3, 0.0)?,
                }
            }
            "sma" => {
                self.arity(2, 3, "sma(0.41, 0, 3)")?;
                Signal::Sma {
                    f: self.num(0)?,
                    t_on: self.num(1)?,
                    t_off: self.opt(2, f64::INFINITY)?,
                }
            }
            "broadcast" => self.broadcast()?,
            "steps" if self.args.iter().any(|a| a.0.contains(':')) => self.inline_steps()?,
            // a data file: piecewise linear, or piecewise constant
            "table" | "steps" => self.data_file()?,
            name => {
                return Err(err(
                    format!("unknown signal `{name}`; the forms are: {FORMS}"),
                    self.lead,
                ))
            }
        })
    }

    /// `ramp(t0, t1, v)`, ending after it starts.
    fn ramp(&self) -> Result<Signal, SignalError> {
        self.arity(3, 3, "ramp(0, 1, 5)")?;
        let (t0, t1) = (self.num(0)?, self.num(1)?);
        if t1 <= t0 {
            return Err(err(
                format!("the ramp must end after it starts ({t1} ≤ {t0})"),
                self.args[1].1,
            ));
        }
        Ok(Signal::Ramp {
            t0,
            t1,
            v: self.num(2)?,
        })
    }

    /// `pulse(period, width, v[, delay])`, the width within the period.
    fn pulse(&self) -> Result<Signal, SignalError> {
        self.arity(3, 4, "pulse(1.0, 0.5, 11.1)")?;
        let period = self.positive(self.num(0)?, 0, "the period")?;
        let width = self.num(1)?;
        if !(0.0..=period).contains(&width) {
            return Err(err(
                format!("the width must lie between 0 and the period ({period})"),
                self.args[1].1,
            ));
        }
        Ok(Signal::Pulse {
            period,
            width,
            v: self.num(2)?,
            delay: self.opt(3, 0.0)?,
        })
    }

    /// `broadcast(p, rate_hz, seed[, v])`: a probability, a positive rate, a whole seed.
    fn broadcast(&self) -> Result<Signal, SignalError> {
        let args = &self.args;
        self.arity(3, 4, "broadcast(0.5, 10, 42)")?;
        let p = self.num(0)?;
        if !(0.0..=1.0).contains(&p) {
            return Err(err(
                format!("the probability must lie in [0, 1], not {p}"),
                args[0].1,
            ));
        }
        let rate = self.positive(self.num(1)?, 1, "the rate")?;
        let seed = args[2].0.trim().parse::<u64>().map_err(|_| {
            err(
                format!("the seed `{}` is not a whole number", args[2].0.trim()),
                args[2].1,
            )
        })?;
        Ok(Signal::Broadcast {
            p,
            rate,
            seed,
            v: self.opt(3, 1.0)?,
            stream: 0,
        })
    }

    /// `steps(t: v, …)`: inline `time: value` pairs, times increasing.
    fn inline_steps(&self) -> Result<Signal, SignalError> {
        let (mut t, mut v) = (Vec::new(), Vec::new());
        for &(a, at) in &self.args {
            let at = at + (a.len() - a.trim_start().len());
            let Some((tt, vv)) = a.split_once(':') else {
                return Err(err(format!("`{}` is not `time: value`", a.trim()), at));
            };
            let number = |x: &str| match x.trim().parse::<f64>() {
                Ok(y) if y.is_finite() => Ok(y),
                _ => Err(err(format!("`{}` is not a finite number", x.trim()), at)),
            };
            let (tt, vv) = (number(tt)?, number(vv)?);
            if let Some(&last) = t.last() {
                if tt <= last {
                    return Err(err(format!("times must increase: {tt} after {last}"), at));
                }
            }
            t.push(tt);
            v.push(vv);
        }
        Ok(Signal::Steps { t, v })
    }

    /// `table(file.csv[, column])` or `steps(file.csv[, column])`: a data file read as
    /// piecewise linear or piecewise constant.
    fn data_file(&self) -> Result<Signal, SignalError> {
        let (name, args) = (self.name, &self.args);
        let form = if name == "table" {
            "table(profile.csv)"
        } else {
            "steps(commands.csv)"
        };
        self.arity(1, 2, form)?;
        let path = args[0].0.trim();
        let column = if args.len() > 1 {
            args[1]
                .0
                .trim()
                .parse::<usize>()
                .map_err(|_| err("the column must be a whole number ≥ 1".into(), args[1].1))?
        } else {
            1
        };
        let text = read_data(std::path::Path::new(path))
            .map_err(|e| err(format!("cannot read `{path}`: {e}"), args[0].1))?;
        Ok(
            match table(&text, column).map_err(|m| err(format!("`{path}`: {m}"), args[0].1))? {
                Signal::Table { t, v } if name == "steps" => Signal::Steps { t, v },
                other => other,
            },
        )
    }
}

/// The number `text` reads as (`v`), refused when it is not finite or when the text is not
/// zero but the number is (`1e-400` underflows to 0: beyond the smallest `f64`, 4.9e-324).
fn literal(text: &str, v: f64, at: usize) -> Result<f64, SignalError> {
    let mantissa = text.split(['e', 'E']).next().unwrap_or("");
    if v == 0.0 && mantissa.bytes().any(|b| (b'1'..=b'9').contains(&b)) {
        return Err(err(
            format!(
                "`{text}` underflows to 0: the smallest positive number is about 4.9e-324; write 0 if that is meant"
            ),
            at,
        ));
    }
    finite(v, at)
}

fn finite(v: f64, at: usize) -> Result<f64, SignalError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SignalError {
            message: format!("{v} is not a finite number"),
            at,
        })
    }
}

/// The most bytes a data file (a `table` signal, `cellc mc` trajectories) may have: 256 MiB.
pub const MAX_DATA_BYTES: u64 = 256 << 20;

/// A data file opened for reading: regular files, pipes and a terminal; a directory or a
/// device such as `/dev/zero` is refused before anything is read, and reading past
/// [`MAX_DATA_BYTES`] is an error that names the limit (not a silent truncation).
pub fn open_data(path: &std::path::Path) -> std::io::Result<impl std::io::Read> {
    cellarray_kernel::files::open_limited(path, MAX_DATA_BYTES, "a data file")
}

/// The text of a data file (see [`open_data`]).
pub fn read_data(path: &std::path::Path) -> std::io::Result<String> {
    let mut text = String::new();
    std::io::Read::read_to_string(&mut open_data(path)?, &mut text)?;
    Ok(text)
}

/// A table signal from CSV text: column 0 is time, `column` (1-based among the values) the
/// value. The rules of `cellc mc`'s data: every row has as many fields as the first line
/// (the header, or the first row), and the values read are finite numbers.
pub fn table(text: &str, column: usize) -> Result<Signal, String> {
    let (mut t, mut v) = (Vec::new(), Vec::new());
    let mut width: Option<usize> = None;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        match width {
            None => width = Some(cells.len()),
            Some(w) if w != cells.len() => {
                return Err(format!(
                    "line {}: {} field{}, but the first line has {w}",
                    n + 1,
                    cells.len(),
                    plural(cells.len())
                ))
            }
            Some(_) => {}
        }
        let parsed: Option<(f64, f64)> = cells
            .first()
            .and_then(|a| a.parse().ok())
            .zip(cells.get(column).and_then(|b| b.parse().ok()));
        if let Some((a, b)) = parsed {
            if !(a.is_finite() && b.is_finite()) {
                return Err(format!(
                    "line {}: `{}` is not a finite number",
                    n + 1,
                    if a.is_finite() {
                        cells[column]
                    } else {
                        cells[0]
                    }
                ));
            }
        }
        match parsed {
            Some((a, b)) => {
                if let Some(&last) = t.last() {
                    if a <= last {
                        return Err(format!(
                            "line {}: times must increase ({a} after {last})",
                            n + 1
                        ));
                    }
                }
                t.push(a);
                v.push(b);
            }
            None if t.is_empty() && n == 0 => continue, // a header
            None => {
                return Err(format!(
                    "line {}: expected numbers in column 1 and column {}",
                    n + 1,
                    column + 1
                ))
            }
        }
    }
    if t.is_empty() {
        return Err("no data rows".into());
    }
    Ok(Signal::Table { t, v })
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // the tests write their fixtures directly
mod tests {
    use super::*;

    #[test]
    fn forms_evaluate() {
        assert_eq!(Signal::parse("2.5").unwrap().value(9.0), 2.5);
        let s = Signal::parse("step(1, 3)").unwrap();
        assert_eq!((s.value(0.99), s.value(1.0)), (0.0, 3.0));
        let r = Signal::parse("ramp(1, 3, 4)").unwrap();
        assert_eq!((r.value(0.0), r.value(2.0), r.value(5.0)), (0.0, 2.0, 4.0));
        let p = Signal::parse("pulse(1, 0.25, 2, 0.5)").unwrap();
        assert_eq!(
            (p.value(0.4), p.value(0.6), p.value(0.8), p.value(1.6)),
            (0.0, 2.0, 0.0, 2.0)
        );
        let s = Signal::parse("sine(2, 0.25, 0)").unwrap();
        assert!((s.value(1.0) - 2.0).abs() < 1e-12);
        let m = Signal::parse("sma(1, 0, 3)").unwrap();
        assert!((m.value(0.0) - 1.0 / (1.0 + 6f64.exp())).abs() < 1e-15);
        assert!(m.value(2.9) > 0.999 && m.value(6.0) < 1e-3);
        let t = table("t,u\n0,0\n1,10\n3,30\n", 1).unwrap();
        assert_eq!(
            (t.value(-1.0), t.value(0.5), t.value(2.0), t.value(9.0)),
            (0.0, 5.0, 20.0, 30.0)
        );
    }

    #[test]
    fn steps_hold_each_value_until_the_next_time() {
        let s = Signal::parse("steps(0: 0.1, 0.35: 0.25, 0.57: 0.3)").unwrap();
        assert_eq!(
            [-1.0, 0.0, 0.349, 0.35, 0.5, 0.57, 9.0].map(|t| s.value(t)),
            [0.1, 0.1, 0.1, 0.25, 0.25, 0.3, 0.3]
        );
        let dir = std::env::temp_dir().join(format!("cellarray-steps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("cmd.csv");
        std::fs::write(&f, "t,a,b\n0,1,5\n2,3,6\n").unwrap();
        let s = Signal::parse(&format!("steps({}, 2)", f.display())).unwrap();
        assert_eq!(
            [0.0, 1.9, 2.0, 5.0].map(|t| s.value(t)),
            [5.0, 5.0, 6.0, 6.0]
        );
        std::fs::write(&f, "t,a\n0,1\n2,3\n1,4\n").unwrap();
        let e = Signal::parse(&format!("steps({})", f.display())).unwrap_err();
        assert!(e.message.contains("times must increase"), "{}", e.message);
        let _ = std::fs::remove_dir_all(&dir);
        let e = Signal::parse("steps(0: 1, 0.5: 2, 0.5: 3)").unwrap_err();
        assert_eq!(
            (e.message.as_str(), e.at),
            ("times must increase: 0.5 after 0.5", 20)
        );
        let e = Signal::parse("steps(0: 1, x: 2)").unwrap_err();
        assert!(
            e.message.contains("`x` is not a finite number"),
            "{}",
            e.message
        );
    }

    #[test]
    fn broadcast_is_reproducible_and_has_the_right_mean() {
        let s = Signal::parse("broadcast(0.3, 10, 7)").unwrap();
        let on = (0..100_000)
            .filter(|&k| s.value(k as f64 / 10.0 + 0.01) > 0.0)
            .count();
        assert!((on as f64 / 1e5 - 0.3).abs() < 0.01, "{on}");
        assert_eq!(s.value(12.34), s.value(12.34));
        let other = s.clone().with_stream(1);
        let same = (0..1000)
            .filter(|&k| (s.value(k as f64 / 10.0) > 0.0) == (other.value(k as f64 / 10.0) > 0.0))
            .count();
        assert!(same < 700, "streams are independent: {same}/1000 agree");
    }

    #[test]
    fn bad_text_says_where() {
        let e = Signal::parse("step(1, x)").unwrap_err();
        assert_eq!((e.message.as_str(), e.at), ("`x` is not a number", 8));
        let e = Signal::parse("stp(1, 2)").unwrap_err();
        assert!(
            e.message.starts_with("unknown signal `stp`"),
            "{}",
            e.message
        );
        let e = Signal::parse("step(1)").unwrap_err();
        assert!(e.message.contains("takes 2 arguments"), "{}", e.message);
        assert!(Signal::parse("broadcast(1.5, 1, 1)").is_err());
        assert!(Signal::parse("pulse(0, 1, 1)").is_err());
        assert!(Signal::parse("step(1, 2").is_err());
    }
}
