// A misspelt argument name.
cellarray::cellarray!(flie = "models/bench.cell", model = "Bench");

// No model name.
cellarray::cellarray!(source = "cell C { force = 0; }");

// A number where a string is expected.
cellarray::cellarray!(source = "cell C { force = 0; }", model = 3);

fn main() {}
