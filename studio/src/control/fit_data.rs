//! Measurements for a fit ([`crate::control::fit`]): a CSV with a time column and one column
//! per measured model output or state, each with an optional weight or noise level, cut to a
//! time window. Owns reading and checking that file; every error names the file, the row (a
//! line number) and the column.

use cellarray::StateSpace;

/// Which model quantity a column measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    Output(usize),
    State(usize),
}

/// How one CSV column is read: its header, the model output or state it measures (by name;
/// `None`: the header itself), and its weight or noise level (one of them, or neither: 1).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColumnSpec {
    pub column: String,
    pub target: Option<String>,
    /// The standard deviation of the column's noise, in its units: weight `1/σ²`.
    pub sigma: Option<f64>,
    /// A relative weight of the column's squared residuals.
    pub weight: Option<f64>,
}

/// What to read from the measurements: the time column's header, the columns (empty: every
/// column whose header is a model output or state), and the window `[t0, t1]` kept.
#[derive(Clone, Debug, PartialEq)]
pub struct DataSpec {
    pub time: String,
    pub columns: Vec<ColumnSpec>,
    pub window: Option<(f64, f64)>,
}

impl Default for DataSpec {
    fn default() -> DataSpec {
        DataSpec {
            time: "t".into(),
            columns: Vec::new(),
            window: None,
        }
    }
}

/// One measured column: its header, what it measures, its weight, whether that weight is
/// `1/σ²` of a stated noise level, and its values at the measurement times.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    pub name: String,
    pub target: Target,
    pub target_name: String,
    pub weight: f64,
    pub noise_given: bool,
    pub values: Vec<f64>,
}

/// The measurements: increasing times (≥ 0) and the measured columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    pub t: Vec<f64>,
    pub columns: Vec<Measured>,
}

impl Measurements {
    /// Whether every column states its noise level (the standard errors are then absolute,
    /// not scaled by the residuals).
    pub fn noise_given(&self) -> bool {
        self.columns.iter().all(|c| c.noise_given)
    }

    /// The number of measured values.
    pub fn len(&self) -> usize {
        self.t.len() * self.columns.len()
    }

    /// Whether there is nothing measured.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Read the measurements `text` (of the file shown as `file`) as `spec` says, for model `ss`.
pub fn read_measurements(
    text: &str,
    file: &str,
    spec: &DataSpec,
    ss: &StateSpace,
) -> Result<Measurements, String> {
    // plain comma-separated lines, as the runtime's `table` signal reads them (no quoting;
    // a header name may be quoted); blank lines are skipped
    let cells = |line: &str| -> Vec<String> {
        line.split(',')
            .map(|c| c.trim().trim_matches('"').to_string())
            .collect()
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, first)) = lines.next() else {
        return Err(format!("{file}: empty; the first line names the columns"));
    };
    let header = cells(first);
    let find = |name: &str| header.iter().position(|h| h == name);
    let Some(t_col) = find(&spec.time) else {
        return Err(format!(
            "{file}: no time column `{}`; its columns are: {} (name it with --time-column)",
            spec.time,
            header.join(", ")
        ));
    };
    let specs = column_specs(spec, &header, t_col, ss, file)?;
    let mut cols = Vec::new();
    for c in &specs {
        let k = find(&c.column).ok_or_else(|| {
            format!(
                "{file}: no column `{}`; its columns are: {}",
                c.column,
                header.join(", ")
            )
        })?;
        cols.push((k, measured(c, ss, file)?));
    }
    let mut t = Vec::new();
    for (row, text) in lines {
        let line = row + 1;
        let record = cells(text);
        if record.len() != header.len() {
            return Err(format!(
                "{file}:{line}: {} values where the header names {} columns",
                record.len(),
                header.len()
            ));
        }
        let cell = |k: usize, name: &str| -> Result<f64, String> {
            let s = record[k].as_str();
            match s.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "{file}:{line}: column `{name}`: `{s}` is not a finite number (every \
                     measurement needs a value; drop the row or the column)"
                )),
            }
        };
        let ti = cell(t_col, &spec.time)?;
        if let Some((t0, t1)) = spec.window {
            if ti < t0 || ti > t1 {
                continue;
            }
        }
        if ti < 0.0 {
            return Err(format!(
                "{file}:{line}: time {ti} is before the run starts at 0"
            ));
        }
        if let Some(&last) = t.last() {
            if ti <= last {
                return Err(format!(
                    "{file}:{line}: times must increase: {ti} after {last}"
                ));
            }
        }
        t.push(ti);
        for (k, m) in cols.iter_mut() {
            m.values.push(cell(*k, &m.name)?);
        }
    }
    if t.is_empty() {
        return Err(format!(
            "{file}: no measurements{}",
            spec.window
                .map(|(a, b)| format!(" in the window [{a}, {b}]"))
                .unwrap_or_default()
        ));
    }
    Ok(Measurements {
        t,
        columns: cols.into_iter().map(|(_, m)| m).collect(),
    })
}

/// The columns asked for, or (none asked for) every column named like an output or state.
fn column_specs(
    spec: &DataSpec,
    header: &[String],
    t_col: usize,
    ss: &StateSpace,
    file: &str,
) -> Result<Vec<ColumnSpec>, String> {
    if !spec.columns.is_empty() {
        return Ok(spec.columns.clone());
    }
    let found: Vec<ColumnSpec> = header
        .iter()
        .enumerate()
        .filter(|&(k, h)| k != t_col && target(ss, h).is_some())
        .map(|(_, h)| ColumnSpec {
            column: h.clone(),
            ..ColumnSpec::default()
        })
        .collect();
    if found.is_empty() {
        return Err(format!(
            "{file}: no column is named like an output or state of {} (outputs: {}); name \
             them with --column COLUMN=OUTPUT",
            ss.model,
            ss.outputs.join(", ")
        ));
    }
    Ok(found)
}

/// The output (first) or state named `name`.
fn target(ss: &StateSpace, name: &str) -> Option<Target> {
    let out = ss.outputs.iter().position(|o| o == name);
    let state = || ss.states.iter().position(|s| s == name);
    out.map(Target::Output)
        .or_else(|| state().map(Target::State))
}

/// An empty measured column for `c`, its target and weight checked.
fn measured(c: &ColumnSpec, ss: &StateSpace, file: &str) -> Result<Measured, String> {
    let name = c.target.clone().unwrap_or_else(|| c.column.clone());
    let target = target(ss, &name).ok_or_else(|| {
        format!(
            "{file}: column `{}` measures `{name}`, which is neither an output nor a state of \
             {}; its outputs are: {}",
            c.column,
            ss.model,
            ss.outputs.join(", ")
        )
    })?;
    let positive = |v: f64, what: &str| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(format!(
                "column `{}`: the {what} must be a positive number, not {v}",
                c.column
            ))
        }
    };
    let weight = match (c.sigma, c.weight) {
        (Some(_), Some(_)) => {
            return Err(format!(
                "column `{}`: give a noise level or a weight, not both",
                c.column
            ))
        }
        (Some(s), None) => 1.0 / positive(s, "noise level")?.powi(2),
        (None, Some(w)) => positive(w, "weight")?,
        (None, None) => 1.0,
    };
    Ok(Measured {
        name: c.column.clone(),
        target,
        target_name: name,
        weight,
        noise_given: c.sigma.is_some(),
        values: Vec::new(),
    })
}
