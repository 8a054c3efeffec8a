//! The error catalogue: every code a [`Diagnostic`](super::Diagnostic) of this project can
//! carry, with a one-line title, an explanation (what is wrong, how to fix it) and a minimal
//! `.cell` model that raises it.
//!
//! This table is the one list of codes: `cellc explain CODE` prints an entry, `cellc explain
//! --list --markdown` writes the README's table, and `compiler/tests/catalogue.rs` checks
//! that every code literal in the sources is listed here, that every entry is used, and
//! that every example, compiled (and stamped, for what only stamping finds), raises exactly
//! its code. The messages themselves stay where each check is made.

/// One code of the catalogue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Entry {
    /// `E0xxx` (an error) or `W0xxx` (a warning).
    pub code: &'static str,
    /// One line: what the code means.
    pub title: &'static str,
    /// What is wrong and how to fix it.
    pub explanation: &'static str,
    /// A minimal `.cell` file that raises this code when compiled, or, for what only
    /// stamping finds, when each of its models is stamped. `None` where no model text can.
    pub example: Option<&'static str>,
    /// For an entry without an example: what raises the code instead.
    pub raised_by: Option<&'static str>,
}

impl Entry {
    /// Whether the code is a warning (`W…`) rather than an error.
    pub fn is_warning(&self) -> bool {
        self.code.starts_with('W')
    }
}

/// Every entry, in the order of the codes.
pub fn entries() -> impl Iterator<Item = &'static Entry> {
    CATALOGUE.iter()
}

/// The entry of `code` (`E0250`, or `e0250`).
pub fn lookup(code: &str) -> Option<&'static Entry> {
    CATALOGUE
        .iter()
        .find(|e| e.code.eq_ignore_ascii_case(code.trim()))
}

/// For a code that is not in the catalogue, the nearest one that is: the same letter and
/// the same hundred (`E0239` → `E0238`, `E250` → `E0250`), or `None`.
pub fn nearest(code: &str) -> Option<&'static Entry> {
    let code = code.trim();
    let (letter, digits) = match code.chars().next()? {
        c if c.is_ascii_alphabetic() => (c.to_ascii_uppercase(), &code[1..]),
        _ => ('E', code),
    };
    if digits.is_empty() || digits.len() > 4 || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: u32 = digits.parse().ok()?;
    let number = |e: &Entry| e.code[1..].parse::<u32>().ok();
    CATALOGUE
        .iter()
        .filter(|e| e.code.starts_with(letter))
        .filter_map(|e| Some((e, number(e)?)))
        .filter(|&(_, m)| m / 100 == n / 100)
        .min_by_key(|&(_, m)| (m.abs_diff(n), m))
        .map(|(e, _)| e)
}

/// The catalogue as a Markdown table (`| code | meaning |`), as the README shows it.
pub fn markdown_table() -> String {
    let mut s = String::from("| code | meaning |\n|---|---|\n");
    for e in entries() {
        s.push_str(&format!("| {} | {} |\n", e.code, e.title));
    }
    s
}

const fn entry(
    code: &'static str,
    title: &'static str,
    explanation: &'static str,
    example: &'static str,
) -> Entry {
    Entry {
        code,
        title,
        explanation,
        example: Some(example),
        raised_by: None,
    }
}

/// Every code, in order.
static CATALOGUE: &[Entry] = &[
    // ---------------------------------------------------------------- files and syntax
    entry(
        "E0001",
        "syntax error",
        "The text does not follow the grammar of `.cell` files: a missing `;`, `}` or \
         expression, a misspelt keyword, a comparison outside `if(…)`, an `import` inside an \
         item. The message says what was expected and what was found, and a help line names \
         the likely fix. Every item of the file is still parsed, so each broken item is \
         reported once and the others are checked.",
        "cell C { force = 1 }",
    ),
    entry(
        "E0002",
        "number too large",
        "A number does not fit: a decimal number beyond the range of a 64-bit float \
         (`1e999`), or a whole number (a cell or mass number, a `connect` line) above \
         4294967295. Write a smaller number, or rescale the units.",
        "cell C { force = 1e999*(xR - xL); }",
    ),
    Entry {
        code: "E0003",
        title: "the model file cannot be read",
        explanation: "The file given to the compiler cannot be read: it does not exist, it is \
                      a directory or a device, it is larger than 16 MiB, or it is not UTF-8 \
                      text (then the error points at the `file:line:col` of its first bad \
                      byte). Check the path, which is relative to the current directory, \
                      and save the model as UTF-8 text.",
        example: None,
        raised_by: Some(
            "reading a model file that does not exist, is a directory or a device, is over \
             16 MiB or is not UTF-8 text (`cellc check no/such.cell`)",
        ),
    },
    entry(
        "E0004",
        "nesting or statement length over the limit",
        "Parentheses nest deeper than 100 levels, or one statement holds more than 1000 \
         operators. The limits keep parsing far from the end of the stack; no real model \
         comes near them. Split the expression into several `let`s.",
        "cell C { force = ((((((((((((((((((((((((((((((((((((((((((((((((((((((((((((\
         (((((((((((((((((((((((((((((((((((((((((xR)))))))))))))))))))))))))))))))))))))))))\
         )))))))))))))))))))))))))))))))))))))))))))))))))))))))))))); }",
    ),
    entry(
        "E0005",
        "an imported file cannot be read",
        "The file named by `import \"…\";` cannot be read, or is not UTF-8 text. The path \
         is relative to the importing file (to the current directory for text given \
         without a file).",
        "import \"no_such_file.cell\";",
    ),
    // ---------------------------------------------------------------- names and cells
    entry(
        "E0100",
        "an item name defined twice",
        "Two cells, arrays or systems of a file (or of the files it imports) have one name. \
         They share one namespace: rename one of them.",
        "cell A { force = 0; }\ncell A { force = 1; }",
    ),
    entry(
        "E0101",
        "a reserved name",
        "A declaration uses a name the language gives a meaning: `xL`, `xR`, `vL`, `vR` and \
         `t` in a cell (its end positions, velocities and time), `zL`, `zR`, `vL`, `vR` for \
         a group of an array (its end inputs), `ground` in a system with a mechanism (the \
         world). Choose another name.",
        "cell C { param t = 1; force = t*(xR - xL); }",
    ),
    entry(
        "E0102",
        "a name declared or set twice",
        "One name is declared twice in one scope: a param, input, state or `let` of a cell; \
         a node, element, coordinate, link, point, path or output of a system; or a param \
         set twice in one cell reference (`Spring(k = 1, k = 2)`). Rename or remove one.",
        "cell C { param a = 1; state a; force = a; }",
    ),
    entry(
        "E0103",
        "a param or `let` used before its definition",
        "A param (or `let`) reads another one defined after it. Params and lets are \
         evaluated in order: move the definition that is read above the one that reads it.",
        "cell C { param a = 2*b; param b = 1; force = a*(xR - xL); }",
    ),
    entry(
        "E0104",
        "a param or `let` that depends on itself",
        "A param (or `let`) reads itself in its own definition. A param is a constant and a \
         `let` a named expression: give it a value that does not refer to itself.",
        "cell C { param a = a + 1; force = a*(xR - xL); }",
    ),
    entry(
        "E0105",
        "a param or initial value that is not a constant",
        "A param or the initial value of a state reads something that changes during a \
         simulation (an input, a state, a `let`, `xL`, `t`, …). Params and initial values may \
         use numbers and params only; use a `let` for expressions of the motion.",
        "cell C { param a = xL; force = a; }",
    ),
    entry(
        "E0106",
        "an unknown name in a cell",
        "An equation of a cell reads a name the cell does not declare. Declare it (a \
         `param`, `input`, `state` or `let`), or correct the spelling; the help line \
         suggests a declared name when one is close.",
        "cell C { param stiff = 1; force = stif*(xR - xL); }",
    ),
    entry(
        "E0107",
        "`der` of an unknown state",
        "`der(x) = …;` names a state the cell does not declare. Declare it with \
         `state x = 0.0;`, or correct the name.",
        "cell C { state w; der(v) = 0; der(w) = 0; force = w; }",
    ),
    entry(
        "E0108",
        "`der` of something that is not a state",
        "`der(x) = …;` names a param, input or `let`, or one of the cell's end positions and \
         velocities (`xL`, `xR`, …). Only states have derivatives: declare it with \
         `state …;`. The motion of a cell's ends is set by the array, not by the cell.",
        "cell C { param a = 1; der(a) = 0; force = a; }",
    ),
    entry(
        "E0109",
        "an equation given twice",
        "A cell gives `der(x)`, `force`, `force_left` or `force_right` twice. Each has one \
         equation: remove one of them.",
        "cell C { force = 1; force = 2; }",
    ),
    entry(
        "E0110",
        "a state without a `der` equation",
        "A cell declares a state but no `der(x) = …;` for it. Add its equation, or remove the \
         state.",
        "cell C { state w = 1; force = w; }",
    ),
    entry(
        "E0111",
        "a cell without a force",
        "A cell gives neither `force` (a tension: the left end feels `force`, the right end \
         `-force`) nor the two end forces `force_left` and `force_right`. Add one of the two \
         forms.",
        "cell C { param a = 1; }",
    ),
    entry(
        "E0112",
        "a tension mixed with end forces",
        "A cell gives `force` and also `force_left` or `force_right`. Give either the \
         tension or both end forces, not both kinds.",
        "cell C { force = 1; force_right = 2; }",
    ),
    entry(
        "E0113",
        "one end force without the other",
        "A cell gives `force_left` without `force_right` (or the other way round). Add the \
         missing one, or write a tension as `force = …;`.",
        "cell C { force_left = xR - xL; }",
    ),
    entry(
        "E0114",
        "an unknown function",
        "An expression calls a function that is not built in. The functions are `exp`, \
         `ln`, `sqrt`, `sin`, `cos`, `tan`, `tanh`, `abs`, `min`, `max`, `if` and `delay` \
         (and, in a mechanism, `x`, `z`, `vx`, `vz`, `length`, `rate`, `arm` and `moment`); \
         the help line suggests the nearest.",
        "cell C { force = sinn(xR); }",
    ),
    entry(
        "E0115",
        "a function called with the wrong number of arguments",
        "A built-in function is called with too many or too few arguments: `if` takes 3, \
         `delay` 2, `max` 2, `exp` 1, and in a mechanism `arm` and `moment` take 2. The help \
         line shows the call.",
        "cell C { force = exp(xR, 2); }",
    ),
    entry(
        "E0116",
        "an `if` condition that is not a comparison",
        "The first argument of `if(…)` must compare two values with `<`, `<=`, `>`, `>=`, \
         `==` or `!=`: `if(a < b, value_if_true, value_if_false)`.",
        "cell C { force = if(xR, 1, 2); }",
    ),
    entry(
        "E0117",
        "a comparison outside an `if` condition",
        "A comparison is an argument of a function other than the condition of `if(…)`. \
         Comparisons have no value of their own: write \
         `if(a < b, value_if_true, value_if_false)`.",
        "cell C { force = max(xR > 1, 0); }",
    ),
    entry(
        "E0118",
        "a value that is not a finite number",
        "A param, a cell argument, a mass or a group's gain evaluates to infinity or NaN: a \
         division by zero, a function outside its domain (`ln(0)`, `sqrt(-1)`), a derived \
         param of a cell set from such a value. Check the expression and the values it \
         reads.",
        "cell C { param a = 1/0; force = a*(xR - xL); }",
    ),
    entry(
        "E0119",
        "a `delay` time that is not a constant",
        "The delay time of `delay(value, tau)` reads something that changes during a \
         simulation. It must be a constant: numbers and params only, e.g. \
         `delay(lCE, 0.01)`.",
        "cell C { state w = 0; force = xR - xL; der(w) = delay(w, xR); }",
    ),
    entry(
        "E0120",
        "an array, system or macro-cell that contains itself",
        "An array, system or macro-cell contains itself, directly or through others (a \
         macro-cell `cell M = system S;` whose system `S` holds `M`, or an array of `M`). \
         Break the cycle.",
        "system S { node l port; node r port; element e = M between l r; }\n\
         cell M = system S;",
    ),
    entry(
        "E0121",
        "a model name its generated files cannot be named after",
        "The C and FMU targets name a model's files and C identifiers after its name, with \
         every character other than a letter or digit an underscore, repeated and leading \
         underscores dropped, in lower case (`Thesis6` → `thesis6.h`, `thesis6_step_rk4`). Two \
         arrays or systems of one file with the same such name (`__x` and `x`, `Arm` and \
         `arm`) would overwrite each other's files, and a name longer than 64 characters \
         makes file names and identifiers longer than systems and C compilers take. Rename \
         the model.",
        "cell C { force = xR - xL; }\n\
         array arm { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n\
         array Arm { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0130",
        "an array or system that expands to too many cells and masses",
        "An array or system stands for more cells and masses than the limit (a million by \
         default) once every macro-cell is expanded into its system: ten macro-cells of ten \
         macro-cells of … stand for 10^k cells in a few lines. The error points at the use \
         that passes the limit; the items that use a refused one are not reported again. Use \
         fewer or smaller cells, or, if the machine has the memory (about a gigabyte per \
         million), raise the limit: `cellc --max-cells N` or the environment variable \
         `CELLC_MAX_CELLS`, `CompileOptions::max_cells` in the library, `max_cells=` in \
         Python's `load`.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | FFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFF ; 1000 | #]; }\n\
         system S { node l port; node m mass 1; node r port; element a = A between l m; element k = Spring between m r; }\n\
         cell M = system S;\n\
         array B { cell = M; mass = 1; fingerprint = [# | FFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFFF ; 1000 | #]; }",
    ),
    // ---------------------------------------------------------------- arrays
    entry(
        "E0201",
        "an array without a topology",
        "An array has neither a fingerprint nor `connect` lines. Add \
         `fingerprint = [# | 1 ; 1 | #];` for a layered array, or lines like \
         `connect 1: 1 -> 2;` (cell 1 from mass 1 to mass 2) for any.",
        "cell C { force = xR - xL; }\narray A { cell = C; mass = 1; }",
    ),
    entry(
        "E0202",
        "a fingerprint and `connect` lines in one array",
        "An array describes its topology both ways. Keep one: a fingerprint for a layered \
         array, `connect` lines for any.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; connect 1: 1 -> 2; }",
    ),
    entry(
        "E0203",
        "an array with two fingerprints",
        "An array gives `fingerprint = …;` twice. Remove one.",
        "cell C { force = xR - xL; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 1 ; 1 | #]; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0204",
        "an unknown cell type",
        "An array's `cell = …;`, or an element of a system, names a cell (or, in a system, \
         an array) that is not defined in the file or its imports. Define it, import it, or \
         correct the name; the help line suggests the nearest.",
        "cell Spring2 { force = xR - xL; }\n\
         array A { cell = Sprng2; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0205",
        "a cell has no param of that name",
        "A cell reference (`Spring(kk = 2)`, in an array, an element or a named cell type) \
         sets a param the cell does not declare. Correct the name; the help line lists the \
         cell's params or suggests the nearest.",
        "array A { cell = Spring(kk = 2); mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0206",
        "a value of an array or system that is not a constant",
        "A cell argument, a mass, a gain or the initial value of a coordinate reads a name \
         that is not a param of the array or system. These values are numbers, expressions \
         of numbers, or the array's or system's own params (`param m = 0.01;`).",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = m; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0207",
        "cells and masses are numbered from 1",
        "A cell or mass number is 0. The first cell is cell 1, and mass 1 is the left end \
         of the array.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; cell 0 = C; }",
    ),
    entry(
        "E0208",
        "a cell connected twice",
        "Two `connect` lines name the same cell. Each cell has exactly one left and one \
         right mass.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; connect 1: 1 -> 2; connect 1: 2 -> 3; }",
    ),
    entry(
        "E0209",
        "a cell without a left or right mass",
        "The `connect` lines number the cells with a gap, or up to a number that more lines \
         would be needed to reach: some cell has no masses. Number the cells 1, 2, … without \
         gaps.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; connect 1: 1 -> 2; connect 3: 2 -> 3; }",
    ),
    entry(
        "E0210",
        "a cell that joins a mass to itself",
        "A `connect` line gives a cell the same mass at both ends, or the array has fewer \
         than two distinct end masses. A cell joins two different masses.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; connect 1: 1 -> 2; connect 2: 2 -> 2; }",
    ),
    entry(
        "E0211",
        "a mass connected to no cell",
        "The masses of an array are numbered 1 to M and one of them is on no `connect` line. \
         Connect it, or renumber the masses so that they run 1, 2, …, M without gaps.",
        "cell C { force = xR - xL; }\narray A { cell = C; mass = 1; connect 1: 1 -> 3; }",
    ),
    entry(
        "E0212",
        "a mass on no path from the left end to the right end",
        "Cells run from their left mass to their right mass, the left end is mass 1 and the \
         right end the last mass; a mass that no chain of cells from the left end to the \
         right end passes through hangs off the array. Reconnect it between the ends.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; connect 1: 1 -> 3; connect 2: 1 -> 2; }",
    ),
    entry(
        "E0213",
        "a cell or mass number out of range",
        "A cell or mass number (in `cell N = …;`, `mass N = …;` or a group) is larger than \
         the array has. The help line gives the range.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; cell 4 = C; }",
    ),
    entry(
        "E0214",
        "a cell type or mass given twice",
        "An array sets its default cell or default mass twice, or gives one cell a type (or \
         one mass a value) in two statements. Remove one.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0215",
        "cells without a cell type",
        "Some cells of an array have no type: there is no default `cell = …;` and no \
         `cell N = …;` for them. Add a default, or a type for each.",
        "cell C { force = xR - xL; }\n\
         array A { mass = 1; fingerprint = [# | 3 ; 2 | #]; cell 2 = C; }",
    ),
    entry(
        "E0216",
        "a mass that is not positive",
        "A mass of an array or a node of a system is zero or negative. Massless junctions \
         are not supported yet: give every inner mass a small positive value (kg).",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 0; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }",
    ),
    entry(
        "E0217",
        "inner masses without a value",
        "An inner mass of an array (neither end) has no value: there is no default \
         `mass = …;` and no `mass N = …;` for it. Add a default, or a value for each.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; fingerprint = [# | 1 | 1 ; 1 | 1 | #]; }",
    ),
    entry(
        "E0218",
        "a group defined twice",
        "Two groups of an array have one name. Rename one, or merge them.",
        "cell C { input u; force = u; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 3 ; 2 | #]; group g = [1]; group g = [2]; }",
    ),
    entry(
        "E0219",
        "a cell input driven twice",
        "A group lists one cell twice, or two groups drive the same input of a cell. Each \
         cell input has one control: remove the cell from one of them.",
        "cell C { input u; force = u; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 3 ; 2 | #]; group g = [1, 2, 2]; }",
    ),
    entry(
        "E0220",
        "a group drives a cell without an input",
        "A group lists a cell whose type declares no `input`. Remove the cell from the \
         group, or give its cell type an input.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; group g = [1]; }",
    ),
    entry(
        "E0221",
        "a group drives an input the cell does not have",
        "`group … drives u;` names an input that a cell of the group does not declare. The \
         note lists the cell's inputs.",
        "cell C { input a; force = a; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 1 ; 1 | #]; group g = [1] drives b; }",
    ),
    entry(
        "E0222",
        "a group must say which input it drives",
        "A group lists a cell with several inputs without `drives NAME`. Add \
         `drives NAME` (one of the cell's inputs) before the `;`.",
        "cell C { input a, b; force = a - b; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 1 ; 1 | #]; group g = [1] drives a; group h = [1]; }",
    ),
    entry(
        "E0223",
        "a group that drives no cells",
        "A group's list of cells is empty. List cell numbers, e.g. `[1, 2]` or `[3..6]`, or \
         remove the group.",
        "cell C { input u; force = u; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; group g = []; }",
    ),
    entry(
        "E0224",
        "an empty range",
        "A range `a..b` of cell or mass numbers has `a` larger than `b`. Write it from the \
         smaller number to the larger: `1..3`.",
        "cell C { input u; force = u; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 3 ; 2 | #]; group g = [3..1]; }",
    ),
    entry(
        "E0225",
        "a `delay` time that is not positive",
        "A concrete cell's `delay(value, tau)` has a delay time that is zero, negative or \
         not finite. A time written as a number is reported at the `delay` itself; one set \
         through params where the params get their values (a cell argument, a tunable \
         param's value). Give a positive delay time in seconds.",
        "cell R { state w = 0; force = xR - xL; der(w) = -delay(w, -0.5); }",
    ),
    entry(
        "E0226",
        "an equation of a cell that is not finite at its initial state",
        "With the settings that made it, an equation of a concrete cell (an array's cell, a \
         system's element) is infinite or NaN at its initial state, its ends at rest at 0, \
         its inputs 0 and t = 0: a logarithm of 0, a division by zero, a square root of a \
         negative number. Guard the expression (`sqrt(max(x, 0))`, `if(…)`) or change the \
         initial values or params.",
        "cell R { param w0 = 1; state w = w0; force = ln(w) + xR - xL; der(w) = -w; }\n\
         system S { node a fixed; node b mass 1; element r = R(w0 = 0) between a b; }",
    ),
    entry(
        "E0227",
        "a `steady` state without a solution",
        "A state declared `steady` starts where its derivative vanishes, solved for \
         `der = 0` at t = 0 with inputs 0 and the other states at their initial values, \
         from the declared value as the guess. No solution was found: the derivative has \
         no root, does not depend on the state, or the solver did not reach one. Found by \
         stamping, at the declaration: change the equation, the guess, or drop `steady`.",
        "cell C { state w = 1 steady; force = xR - xL + w; der(w) = w*w + 1; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    // ---------------------------------------------------------------- systems
    entry(
        "E0230",
        "a free node without a mass",
        "A node of a system has no kind: write `fixed`, `input`, `port` or `mass <kg>` \
         before the `;`. Massless junctions are future work: give a free node a small \
         positive mass.",
        "system S { node a fixed; node b; element s = Spring between a b; }",
    ),
    entry(
        "E0231",
        "an unknown node",
        "An element's `between` or an output (`NAME.x`) names a node (or element) the system \
         does not declare. Declare it, e.g. `node NAME mass 0.1;`, or correct the name.",
        "system S { node a fixed; node b mass 1; element s = Spring between a c; }",
    ),
    entry(
        "E0232",
        "an element on one node",
        "An element sits `between` a node and itself. An element joins two different nodes.",
        "system S { node a fixed; node b mass 1; element s = Spring between a a; \
         element t = Spring between a b; }",
    ),
    entry(
        "E0233",
        "a node with no element",
        "A node of a system has nothing attached to it. Attach an element with \
         `element … between …`, or remove the node.",
        "system S { node a fixed; node b mass 1; node c mass 1; \
         element s = Spring between a b; }",
    ),
    entry(
        "E0234",
        "a free node that nothing holds",
        "A group of free (mass) nodes is connected to no fixed, input or port node, so it \
         floats: a floating body has no static equilibrium. Attach an element (a spring, \
         say) to a `fixed` node.",
        "system S { node a mass 1; node b mass 1; element s = Spring between a b; }",
    ),
    entry(
        "E0235",
        "params set on an array element",
        "A system places an array as an element and gives it params (`A(k = 2)`). An array \
         has no params to set: set cell params inside the array, e.g. \
         `cell = DampedHill(kse = 400);`.",
        "array A { cell = Spring; mass = 1; fingerprint = [# | 1 ; 1 | #]; }\n\
         system S { node a fixed; node b mass 1; element e = A(k = 2) between a b; }",
    ),
    entry(
        "E0236",
        "an unknown field in an output",
        "`output y = NAME.FIELD;` asks for a field that does not exist. A node has `x` \
         (position), `v` (velocity) and `force` (what its elements exert on it); an \
         element has `force`, `force_left` and `force_right`; a coordinate has no fields \
         (output the coordinate itself, or `rate(q)`).",
        "system S { node a fixed; node b mass 1; element s = Spring between a b; \
         output y = b.speed; }",
    ),
    entry(
        "E0237",
        "a macro-cell of an unknown system",
        "`cell M = system S;` names a system that is not defined in the file or its \
         imports. Define it, or correct the name.",
        "system Stage { node l port; node r port; element s = Spring between l r; }\n\
         cell M = system Stag;",
    ),
    entry(
        "E0238",
        "a macro-cell without exactly two ports",
        "A system used as a cell (`cell M = system S;`) must have exactly two `port` nodes, \
         its left and right ends (the first port is the left end), and no `input` node: a \
         macro-cell's only prescribed nodes are its ports.",
        "system S { node a fixed; node b mass 1; element s = Spring between a b; }\n\
         cell M = system S;",
    ),
    // ---------------------------------------------------------------- params
    entry(
        "E0240",
        "a param declared twice in an array or system",
        "An array or system declares one param twice. Remove or rename one.",
        "array A { param m = 1; param m = 2; cell = Spring; mass = m; \
         fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0241",
        "a tunable param where a constant is needed",
        "A tunable param is a parameter of the compiled model that may change between runs; \
         it may set cell params and masses, but not what is fixed when the model is built: \
         another param's value, a group's gain, an initial state or coordinate, an output \
         of the mechanism. Use a number or a plain `param` there.",
        "cell C { input u; force = u; }\narray A { tunable param g = 2; cell = C; mass = 1; \
         fingerprint = [# | 1 ; 1 | #]; group all = [1] gain g; }",
    ),
    entry(
        "E0242",
        "`tunable` in a cell",
        "A cell declares a `tunable param`. A tunable param belongs to the array or system \
         being compiled, so that every cell set from it shares one model parameter: write \
         `param k = …;` in the cell, declare `tunable param k = …;` in the array or system, \
         and set it: `cell = C(k = k);`.",
        "cell C { tunable param k = 1; force = k*(xR - xL); }",
    ),
    entry(
        "E0243",
        "a tunable param named like a variable of the array",
        "A tunable param is a variable of the compiled model (an FMU parameter): its name \
         must differ from the array's inputs (`zL`, `zR`, `vL`, `vR`, groups), outputs \
         (`F_L`, `F_R`) and states (`p2`, `v2`, …). Rename the param.",
        "array A { tunable param F_L = 2; cell = Spring(k = F_L); mass = 1; \
         fingerprint = [# | 1 ; 1 | #]; }",
    ),
    entry(
        "E0244",
        "a named cell type of an unknown base",
        "`cell X = Base(…);` names a base cell that is not defined. Define it, or correct \
         the name; an array cannot be a base (place it as an element instead).",
        "cell Hill { param k = 1; force = k*(xR - xL); }\ncell H2 = Hil(k = 2);",
    ),
    entry(
        "E0245",
        "a named cell type based on a macro-cell",
        "`cell X = Base(…);` copies a cell with new param defaults, but its base is a \
         macro-cell (a system used as a cell), which has no params to set. Set the params \
         on the elements of its system instead.",
        "system Two { node l port; node r port; element k = Spring between l r; }\n\
         cell Stage = system Two;\ncell S2 = Stage(k = 1);",
    ),
    entry(
        "E0246",
        "a param that cannot become an input",
        "`cell X = Base(…) input p;` makes param `p` of the base an input of the new type, \
         but `p` is not a param of the base, is already an input, or is needed as a \
         constant (another param or an initial value is computed from it when the model is \
         built).",
        "cell C { param k = 1; force = k*(xR - xL); }\ncell D = C input kk;",
    ),
    // ---------------------------------------------------------------- mechanisms
    entry(
        "E0250",
        "an unknown name in a mechanism",
        "A joint, point, path, element, energy or output of a mechanism names a coordinate, \
         link, point, path or element the system does not declare. Declare it, or correct \
         the name; the help line suggests the nearest of the right kind.",
        "system S { coord q = 0; link a revolute qq { mass = 1; inertia = 0.1; } }",
    ),
    entry(
        "E0251",
        "a name of the wrong kind",
        "A name of a mechanism is used as something it is not: a node `along` which an \
         element is placed, a coordinate `between` two nodes, `ref` on an element along a \
         coordinate, a point or link read as a value, a link's fields, `wraps ground`. The \
         help line says what is expected there.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         point p on a at (0, -0.3); point h on p at (0, 0); }",
    ),
    entry(
        "E0252",
        "a coordinate driven by two joints",
        "Two links turn or slide on one coordinate. Each joint needs a coordinate of its \
         own: declare another `coord`.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         link b revolute q on a { mass = 1; inertia = 0.1; } }",
    ),
    entry(
        "E0253",
        "a joint loop",
        "A chain of links jointed `on` each other comes back to where it started. A planar \
         serial linkage is a tree: every chain of parents ends at the ground. Joint one of \
         them `on ground` (the default) or on a link outside the loop.",
        "system S { coord q = 0; link a revolute q on a { mass = 1; inertia = 0.1; } }",
    ),
    entry(
        "E0254",
        "a coordinate that nothing moves",
        "A coordinate has no inertia: no joint, element or energy uses it, so its equation \
         of motion is empty. Joint a link on it, write a kinetic energy with `rate(q)`, or \
         remove it.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         coord lone = 0; }",
    ),
    entry(
        "E0255",
        "a path of fewer than two points, or with a conditional end",
        "A path needs at least its origin and insertion, and only via points between its \
         ends may wrap a joint (`wraps LINK`): the ends are always used.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         point o on ground at (0.1, 0); path m = o; }",
    ),
    entry(
        "E0256",
        "a missing, zero or misplaced joint axis",
        "A prismatic joint needs the direction it slides along (`prismatic s axis (1, 0)`, \
         in the parent's frame, or `axis world (1, 0)`), and that direction must not be \
         zero; a revolute joint has no axis.",
        "system S { coord s = 0; link a prismatic s { mass = 1; } }",
    ),
    entry(
        "E0257",
        "a negative mass or inertia of a link",
        "A link's `mass` or `inertia` is negative. Both are zero or positive.",
        "system S { coord q = 0; link a revolute q { mass = -1; inertia = 0.1; } }",
    ),
    entry(
        "E0258",
        "an unknown link property",
        "A link sets a property that does not exist. A link's properties are `length`, \
         `com` (the distance of its centre of mass from the joint), `mass`, `inertia` (about \
         the centre of mass) and `gravity` (a factor on the system's gravity).",
        "system S { coord q = 0; link a revolute q { mas = 1; inertia = 0.1; } }",
    ),
    entry(
        "E0259",
        "reversed limits, or an initial value outside them",
        "A coordinate's `limits [lo, hi]` have `lo` above `hi`, or its initial value lies \
         outside them. Write the limits from the lower to the upper, and start the \
         coordinate inside them.",
        "system S { coord q = 2 limits [-1, 1]; link a revolute q { mass = 1; inertia = 0.1; } }",
    ),
    entry(
        "E0260",
        "`moment(…)` not a whole output, or of an element not placed `along`",
        "`moment(ELEMENT, COORD)` is the generalized force of an element placed `along` a \
         path or a coordinate on one coordinate. It is an output of its own \
         (`output M = moment(e, q);`), not part of an expression, and an element placed \
         `between` two nodes has none: output its force, `NAME.force`.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         element e = Torque along q; output y = 2*moment(e, q); }",
    ),
    entry(
        "E0261",
        "a mechanism in a macro-cell",
        "A system with a mechanism (coordinates, links, points, paths, energies) is used as \
         a cell. Macro-cells are 1-D: their states and forces act between two ports. \
         Simulate the system as a model of its own, or move the 1-D part that is the cell \
         into a system without a mechanism.",
        "system Arm { node l port; node r port; element k = Spring between l r;\n\
         coord q = 0; link a revolute q { mass = 1; inertia = 0.1; } }\n\
         cell ArmCell = system Arm;",
    ),
    entry(
        "E0262",
        "a mechanism expression that reads what it cannot",
        "An energy or output of a mechanism reads a name of cell equations (`xL`, `xR`, \
         `vL`, `vR`, `t`) or uses `delay`, or a potential energy reads rates. The \
         mechanism's expressions read its coordinates, `rate(COORD)`, `x(P)`, `z(P)`, \
         `vx(P)`, `vz(P)`, `length(PATH)`, `rate(PATH)`, `arm(PATH, COORD)` and the system's \
         params; a potential is a function of the posture only.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         kinetic = xL^2; }",
    ),
    entry(
        "E0263",
        "a mechanism setting given twice",
        "`gravity`, `kinetic`, `potential`, or a property of one link is given twice. Give \
         it once.",
        "system S { coord q = 0; link a revolute q { mass = 1; mass = 2; inertia = 0.1; } }",
    ),
    entry(
        "E0264",
        "a function argument that is not a name",
        "`x(…)`, `z(…)`, `vx(…)`, `vz(…)`, `length(…)`, `rate(…)`, `arm(…)` and `moment(…)` \
         take names (of a point, a path, a coordinate, an element), not expressions.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         point p on a at (0, -0.3); output y = x(p + 1); }",
    ),
    // ---------------------------------------------------------------- found by stamping
    entry(
        "E0270",
        "an equation not finite at the model's initial state",
        "Stamping evaluates every equation at the model's initial state (t = 0, inputs 0, \
         every state at its initial value, a mechanism at its initial posture) and one is \
         infinite or NaN there, although the cell alone could start (E0226 checks it with \
         its ends at rest at 0). Reported at the equation, with the zero, subnormal or huge \
         params it reads labelled. Guard the expression (`sqrt(max(x, 0))`, `if(…)`) or \
         change the initial values or params.",
        "cell Stop { force = ln(1 - (xR - xL)); }\n\
         system S { coord q = 1; link a revolute q { mass = 1; inertia = 0.1; }\n\
         element e = Stop along q; }",
    ),
    entry(
        "E0271",
        "a coefficient of an equation that is not finite",
        "Once its params are folded in, a coefficient or constant of an equation is \
         infinite or NaN (`(vR - c)/b` with `b = 4.9e-324`, `1/p` with `p = 0` in a branch \
         the initial state does not take), or the entries that the cells on one node add \
         to the model's matrices overflow (beyond about 1.8e308). Found by stamping, \
         reported at the equation with its params labelled: change the param's value, or \
         rescale the units.",
        "cell RC { param b = 4.9e-324; state c = 0.0; force = c; der(c) = (vR - c)/b; }\n\
         array A { cell = RC; mass = 1.0; fingerprint = [# | 1 ; 1 | #]; }",
    ),
    Entry {
        code: "E0272",
        title: "an equation that cannot be evaluated during a run",
        explanation: "During a simulation an equation of a cell gave a value that is not a \
                      number (a square root or logarithm of a negative number, a division by \
                      zero) at a time and state the initial state did not reach. The error \
                      points at the equation and gives the time. Guard the expression \
                      (`sqrt(max(x, 0))`, `if(…)`), or check the params and the initial \
                      state.",
        example: None,
        raised_by: Some(
            "`cellc simulate` on a model whose equation fails later in the run, e.g. \
             `der(w) = -w + sqrt(0.001 - t);` simulated past t = 0.001 s",
        ),
    },
    // ---------------------------------------------------------------- fingerprints
    entry(
        "E0300",
        "a malformed fingerprint",
        "A fingerprint `[front ; back]` does not describe a layered topology: rows with \
         different layer counts, an empty layer, `#` anywhere but the ends, a mask that \
         takes a cell the previous layer does not send or a cell twice, a count of 0, ends \
         with more than one mass. The message says which layer, mass or cell; a mask wider \
         than the previous layer's cells needs is refused before it is decoded, and at most \
         16 errors are reported per fingerprint.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 3 ; 1 | #]; }",
    ),
    // ---------------------------------------------------------------- mechanisms, stamped
    entry(
        "E0401",
        "a kinetic energy that is not a quadratic form in the rates",
        "Lagrange's equations here need `T = ½ q̇ᵀ M(q) q̇`: doubling every rate must \
         quadruple the kinetic energy and zero rates must give zero. Found by stamping, at \
         a few postures and rates. Write every term of `kinetic` as a product of two rates \
         (or a squared velocity), and put terms without rates in `potential`.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         kinetic = rate(q); }",
    ),
    entry(
        "E0402",
        "a mass matrix that is not positive definite",
        "At the initial posture the mass matrix of the mechanism is not positive definite: \
         some coordinate moves no mass or inertia (the message names it). Found by \
         stamping. Give the link that coordinate moves a mass or an inertia, or add a \
         `kinetic` term in its rate.",
        "system S { coord q = 0; link a revolute q { length = 0.3; mass = 0; } }",
    ),
    entry(
        "E0403",
        "a mechanism that cannot be evaluated at its initial posture",
        "At the initial posture a path length or rate, a path's derivative, the mass matrix \
         or the Coriolis and gravity terms is not finite, most often because two \
         consecutive points of a path coincide there. Found by stamping. Give the path \
         points distinct positions at this posture.",
        "system S { coord q = 0; link a revolute q { mass = 1; inertia = 0.1; }\n\
         point o on ground at (0, -0.3); point p on a at (0, -0.3); path m = o, p;\n\
         element e = Spring along m; }",
    ),
    entry(
        "E0404",
        "a wrapped joint on the tested line in the zero configuration",
        "A conditional via point (`v wraps LINK`) is used while the straight line from the \
         last used point to the insertion passes between it and the joint of LINK, the \
         joint's side being taken in the zero configuration. Found by stamping: when the \
         joint lies on that line there, there is no side to compare with. Move a point of \
         the path a little off the line.",
        "system Arm { coord psi = 0.3;\n\
         link upper revolute psi { length = 0.3; mass = 1; inertia = 0.01; }\n\
         point o on ground at (0, 0.1); point v on ground at (0.02, 0.0);\n\
         point i on upper at (0, -0.2); path p = o, v wraps upper, i; }",
    ),
    // ---------------------------------------------------------------- analysis
    Entry {
        code: "E0501",
        title: "a model the static analysis does not take",
        explanation: "`analyze` takes an array or a two-port system (two `port` nodes, no \
                      `input` node) whose cells are affine: a nonlinear cell (the error \
                      points at its cell type), a system with another number of ports or an \
                      input node (at the system) has no static force function to compute. \
                      Simulate a nonlinear model to steady state instead, or give the system \
                      exactly two ports.",
        example: None,
        raised_by: Some(
            "`cellc analyze` on an array of nonlinear cells or on a system that is not a \
             two-port",
        ),
    },
    Entry {
        code: "E0502",
        title: "a model whose static analysis has no answer",
        explanation: "The static analysis of the model (at its name) has no answer: its \
                      end-to-end stiffness is zero (the free displacement is unbounded), its \
                      matrix A is singular (a mass joined to neither end, cells without \
                      stiffness), its ends are not joined by cells, or no control input moves \
                      the tension (nothing to normalise by). Add stiffness between the ends, \
                      or an input to the cells.",
        example: None,
        raised_by: Some(
            "`cellc analyze` on an array of force-only cells (zero stiffness) or of \
             cells without an input (no maximum force)",
        ),
    },
    // ---------------------------------------------------------------- warnings
    entry(
        "W0201",
        "a value set on an end mass",
        "`mass N = …;` sets mass 1 (the left end) or the last mass (the right end) of an \
         array. The ends of a bare array move as its inputs prescribe, so the value has no \
         effect; attach a load in a `system` to give an end a mass.",
        "cell C { force = xR - xL; }\n\
         array A { cell = C; mass = 1; fingerprint = [# | 1 ; 1 | #]; mass 1 = 2; }",
    ),
    entry(
        "W0202",
        "cells in no group",
        "Some cells with an input are in no group of an array that has groups: their input \
         stays 0. Add them to a group, or ignore the warning if that is meant.",
        "cell C { input u; force = u; }\narray A { cell = C; mass = 1; \
         fingerprint = [# | 3 ; 2 | #]; group g = [1]; }",
    ),
    entry(
        "W0203",
        "a path (or a segment of one) of zero length",
        "Two consecutive points of a path are at one place at every posture: the same point \
         twice, or points fixed at one spot of one frame (a point at a revolute link's origin \
         is at its joint). That segment adds nothing to the path's length and has no \
         direction, so the force along it acts nowhere; a path of two such points has no \
         length at all. Drop the repeated point or move one of the two.",
        "system S { coord q = 0.5; link l revolute q { length = 0.3; com = 0.15; mass = 1; inertia = 0.01; }\n\
         point a on ground at (0.1, 0); point b on l at (0, -0.2);\n\
         path p = a, b, b; element s = Spring along p ref 0.1; }",
    ),
];
