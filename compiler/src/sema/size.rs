//! The expanded size of arrays, systems and macro-cells, estimated before anything is
//! expanded, and the limit on it (E0130).
//!
//! A macro-cell stands for its whole system, so a model of a few lines can stand for
//! billions of cells (ten macro-cells of ten macro-cells of …). Each item's size is counted
//! when it is checked, from the sizes of the items it uses (saturating, so it cannot
//! overflow), and an item larger than the limit is refused at the use that makes it so,
//! before its cells, inputs and states are listed.

use crate::diagnostics::{Diagnostic, Span};
use crate::ir;

/// The default limit on a model's expanded size: its cells and its masses (nodes other
/// than a macro-cell's ports) once every macro-cell is expanded, a million. A model that
/// size takes about a gigabyte to compile and stamp.
pub const MAX_CELLS: u64 = 1_000_000;

/// The expanded size of every checked array and system, and the limit.
pub(crate) struct Sizes {
    pub limit: u64,
    arrays: Vec<u64>,
    systems: Vec<u64>,
}

impl Sizes {
    pub fn new(limit: u64) -> Self {
        Sizes {
            limit,
            arrays: Vec::new(),
            systems: Vec::new(),
        }
    }

    /// One cell of type `ct`: 1, or the size of a macro-cell's system.
    pub fn cell(&self, ct: &ir::CellType) -> u64 {
        ct.system
            .and_then(|s| self.systems.get(s.index()).copied())
            .unwrap_or(1)
    }

    pub fn array(&self, a: ir::ArrayId) -> u64 {
        self.arrays.get(a.index()).copied().unwrap_or(1)
    }

    /// Record the size of the array just added to the module (arrays are added in order).
    pub fn push_array(&mut self, size: u64) {
        self.arrays.push(size);
    }

    pub fn push_system(&mut self, size: u64) {
        self.systems.push(size);
    }
}

/// A running total of an item's size: its own masses or nodes, then each use of a cell or
/// an array, refused once the total passes the limit.
pub(crate) struct Tally {
    total: u64,
    limit: u64,
}

impl Tally {
    pub fn new(sizes: &Sizes, own: u64) -> Self {
        Tally {
            total: own,
            limit: sizes.limit,
        }
    }

    pub fn total(&self) -> u64 {
        self.total
    }

    /// Add `count` uses of something of `each` cells and masses, used at `at`; E0130 when
    /// the total passes the limit. `what` names the item (`array \`A\``), `used` what is used.
    pub fn add(
        &mut self,
        count: u64,
        each: u64,
        at: Span,
        what: &str,
        used: &str,
    ) -> Result<(), Diagnostic> {
        self.total = self.total.saturating_add(count.saturating_mul(each));
        if self.total <= self.limit {
            return Ok(());
        }
        let times = if count == 1 {
            String::new()
        } else {
            format!("{} × ", count)
        };
        Err(Diagnostic::error(
            "E0130",
            format!(
                "{what} expands to {} cells and masses, more than the limit of {}",
                approx(self.total),
                approx(self.limit)
            ),
        )
        .at(at, format!("{times}`{used}`, {} cells and masses each", approx(each)))
        .note("every macro-cell is expanded into its system's cells and masses; a model this large would exhaust the memory")
        .help("use fewer or smaller cells, or raise the limit if the machine has the memory"))
    }
}

/// `n` exactly below a million, else with three significant digits (`1.11e7`); `u64::MAX`
/// stands for a size that saturated.
fn approx(n: u64) -> String {
    if n == u64::MAX {
        "more than 1.8e19".to_string()
    } else if n < 1_000_000 {
        n.to_string()
    } else {
        format!("{:.3e}", n as f64)
            .replace(".000e", "e")
            .replace("00e", "e")
            .replace("0e", "e")
    }
}

#[cfg(test)]
mod tests {
    use super::approx;

    #[test]
    fn sizes_are_short() {
        assert_eq!(approx(999_999), "999999");
        assert_eq!(approx(2_000_000), "2e6");
        assert_eq!(approx(11_111_110), "1.111e7");
        assert_eq!(approx(12_000_000), "1.2e7");
        assert_eq!(approx(u64::MAX), "more than 1.8e19");
    }
}
