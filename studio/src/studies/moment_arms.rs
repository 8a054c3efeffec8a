//! Path lengths and moment arms of a mechanism over a posture range: one coordinate swept,
//! the others held, every rate zero — the table behind `cellc moment-arms`.
//!
//! A moment arm is `r = −∂l/∂q` (positive: the element's tension drives the coordinate
//! positive), taken from the stamped mechanism's own Jacobian of each element's path, so the
//! table shows exactly what the simulation uses.

use cellarray::StateSpace;

/// Why the moment arms cannot be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum MomentArmsError {
    /// The model has no generalized coordinates.
    NoCoordinates { model: String },
    /// No coordinate of that name; the model's coordinates.
    NoCoordinate {
        model: String,
        name: String,
        coords: Vec<String>,
    },
    /// No element is placed along a path.
    NoPath { model: String },
    /// The swept coordinate is also held.
    SweptAndHeld { name: String },
}

impl std::fmt::Display for MomentArmsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MomentArmsError::NoCoordinates { model } => write!(
                f,
                "`{model}` has no generalized coordinates (no `coord` in the system)"
            ),
            MomentArmsError::NoCoordinate {
                model,
                name,
                coords,
            } => write!(
                f,
                "`{model}` has no coordinate `{name}`; its coordinates are: {}",
                coords.join(", ")
            ),
            MomentArmsError::NoPath { model } => write!(
                f,
                "`{model}` has no element placed along a path: there are no moment arms to show"
            ),
            MomentArmsError::SweptAndHeld { name } => write!(
                f,
                "`{name}` is the swept coordinate; it cannot also be held"
            ),
        }
    }
}

impl std::error::Error for MomentArmsError {}

/// One element's path length and its moment arm about every coordinate.
pub type LengthAndArms = (f64, Vec<f64>);

/// The sweep: one row per value of the coordinate.
#[derive(Clone, Debug, PartialEq)]
pub struct MomentArms {
    /// The swept coordinate.
    pub coord: String,
    /// Per element placed along a path: its name and its path's.
    pub elements: Vec<(String, String)>,
    /// The coordinates' names (the moment arms are about each).
    pub coords: Vec<String>,
    /// `(value of the coordinate, per element (length, moment arm about each coordinate))`.
    pub rows: Vec<(f64, Vec<LengthAndArms>)>,
}

impl MomentArms {
    /// CSV: the coordinate (as `shown`, one per row: the values the user asked for, in
    /// their unit), then per element `<element>.length` and `<element>.arm_<coord>`.
    pub fn csv(&self, shown: &[f64]) -> String {
        let mut head = vec![self.coord.clone()];
        for (e, _) in &self.elements {
            head.push(format!("{e}.length"));
            head.extend(self.coords.iter().map(|c| format!("{e}.arm_{c}")));
        }
        let mut out = head.join(",") + "\n";
        for ((_, per), q) in self.rows.iter().zip(shown) {
            let mut cells = vec![format!("{q}")];
            for (l, arms) in per {
                cells.push(format!("{l}"));
                // (+ 0.0: a zero arm prints as 0, not -0)
                cells.extend(arms.iter().map(|a| format!("{}", a + 0.0)));
            }
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

/// Sweep coordinate `coord` of `ss` over `values`; `at` sets other coordinates (by name),
/// the rest keep their initial values.
pub fn moment_arms(
    ss: &StateSpace,
    coord: &str,
    values: &[f64],
    at: &[(String, f64)],
) -> Result<MomentArms, MomentArmsError> {
    let m = &ss.mechanism;
    if m.is_empty() {
        return Err(MomentArmsError::NoCoordinates {
            model: ss.model.clone(),
        });
    }
    let index = |name: &str| {
        m.names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| MomentArmsError::NoCoordinate {
                model: ss.model.clone(),
                name: name.to_string(),
                coords: m.names.clone(),
            })
    };
    let c = index(coord)?;
    if m.n_aux == 0 {
        return Err(MomentArmsError::NoPath {
            model: ss.model.clone(),
        });
    }
    let mut x = ss.x0.clone();
    for &(_, v) in &m.coords {
        x[v] = 0.0;
    }
    for (name, value) in at {
        let k = index(name)?;
        if k == c {
            return Err(MomentArmsError::SweptAndHeld { name: name.clone() });
        }
        x[m.coords[k].0] = *value;
    }
    let mut work = vec![0.0; m.work_len().0];
    let p = ss.param_defaults();
    let mut rows = Vec::with_capacity(values.len());
    for &q in values {
        x[m.coords[c].0] = q;
        m.eval(&x, &p, &mut work);
        rows.push((q, m.lengths_and_arms(&work)));
    }
    Ok(MomentArms {
        coord: coord.to_string(),
        elements: m
            .aux_info
            .iter()
            .map(|a| (a.element.clone(), a.path.clone()))
            .collect(),
        coords: m.names.clone(),
        rows,
    })
}
