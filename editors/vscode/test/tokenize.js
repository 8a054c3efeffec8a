// Tokenize .cell files with the extension's TextMate grammar (vscode-textmate, the engine
// VS Code uses) and check the scopes: keywords, numbers, comments and strings.
// Usage: node tokenize.js FILE.cell… ; exits 1 listing every wrong token. CELL_GRAMMAR=FILE
// tokenizes with another grammar file (the test checks that a broken one fails).
const fs = require("fs");
const path = require("path");
const vsctm = require("vscode-textmate");
const oniguruma = require("vscode-oniguruma");

const KEYWORDS = new Set(("import cell array system param tunable input state steady let der force force_left " +
  "force_right mass fingerprint connect group gain drives node element between output fixed port along ref " +
  "coord rate limits link revolute prismatic on at axis world point path wraps gravity kinetic potential").split(" "));
const NUMBER = /^(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?$/;

async function grammar() {
  const wasm = fs.readFileSync(path.join(path.dirname(require.resolve("vscode-oniguruma")), "onig.wasm"));
  await oniguruma.loadWASM(wasm.buffer);
  const registry = new vsctm.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (p) => new oniguruma.OnigScanner(p),
      createOnigString: (s) => new oniguruma.OnigString(s),
    }),
    loadGrammar: async () => {
      const file = process.env.CELL_GRAMMAR || path.join(__dirname, "..", "syntaxes", "cell.tmLanguage.json");
      return vsctm.parseRawGrammar(fs.readFileSync(file, "utf8"), file);
    },
  });
  return registry.loadGrammar("source.cell");
}

function check(g, name, text, counts, wrong) {
  let stack = vsctm.INITIAL;
  text.split("\n").forEach((line, n) => {
    const r = g.tokenizeLine(line, stack);
    stack = r.ruleStack;
    for (const t of r.tokens) {
      const word = line.slice(t.startIndex, t.endIndex);
      const scopes = t.scopes.join(" ");
      const inComment = scopes.includes("comment.");
      const inString = scopes.includes("string.");
      const where = `${name}:${n + 1}:${t.startIndex + 1}: \`${word}\` has scopes ${scopes}`;
      if (inComment) counts.comment++;
      if (inString) counts.string++;
      if (inComment || inString) continue;
      const w = word.trim();
      if (w.startsWith("//") || w.startsWith("/*")) wrong.push(`${where} (a comment)`);
      else if (w.startsWith('"')) wrong.push(`${where} (a string)`);
      // a name being declared may be spelled like a keyword (`output force = …;`)
      else if (KEYWORDS.has(w) && /\b(variable\.other\.definition|entity\.name)\./.test(scopes)) counts.name++;
      else if (KEYWORDS.has(w)) {
        if (/\b(keyword|storage)\./.test(scopes)) counts.keyword++;
        else wrong.push(`${where} (a keyword)`);
      } else if (NUMBER.test(w) && !scopes.includes("fingerprint")) {
        if (scopes.includes("constant.numeric")) counts.number++;
        else wrong.push(`${where} (a number)`);
      }
    }
  });
}

grammar().then((g) => {
  const counts = { keyword: 0, number: 0, comment: 0, string: 0, name: 0 };
  const wrong = [];
  for (const f of process.argv.slice(2)) check(g, f, fs.readFileSync(f, "utf8"), counts, wrong);
  console.log(JSON.stringify(counts));
  if (wrong.length) {
    console.error(wrong.join("\n"));
    process.exit(1);
  }
});
