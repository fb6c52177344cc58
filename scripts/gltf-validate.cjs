// Runs the Khronos glTF-Validator (npm gltf-validator, installed by scripts/setup.sh into
// target/tools/gltf-validator) on the files given, reading external buffers next to each file, and
// prints one JSON line per file: {"file", "errors", "warnings", "infos", "messages"} where
// "messages" lists every error and warning as "CODE at POINTER: message".
//
//     node scripts/gltf-validate.cjs [--validator DIR] FILE...
//
// Exits 2 when the validator is not installed (tests/gltf_validator.rs fails then, it never skips).
"use strict";
const fs = require("fs");
const path = require("path");

const args = process.argv.slice(2);
let dir = path.join(__dirname, "..", "target", "tools", "gltf-validator");
if (args[0] === "--validator") {
  dir = args[1];
  args.splice(0, 2);
}
let validator;
try {
  validator = require(path.join(path.resolve(dir), "node_modules", "gltf-validator"));
} catch (error) {
  console.error(`gltf-validator is not installed in ${dir} (run scripts/setup.sh): ${error.message}`);
  process.exit(2);
}

async function check(file) {
  const bytes = fs.readFileSync(file);
  const report = await validator.validateBytes(new Uint8Array(bytes), {
    uri: path.basename(file),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        const full = path.resolve(path.dirname(file), decodeURIComponent(uri));
        fs.readFile(full, (err, data) => (err ? reject(err.toString()) : resolve(new Uint8Array(data))));
      }),
  });
  const issues = report.issues;
  const messages = issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => `${m.code} at ${m.pointer || m.offset || ""}: ${m.message}`);
  return {
    file,
    errors: issues.numErrors,
    warnings: issues.numWarnings,
    infos: issues.numInfos,
    messages,
  };
}

(async () => {
  for (const file of args) {
    try {
      console.log(JSON.stringify(await check(file)));
    } catch (error) {
      console.log(JSON.stringify({ file, errors: 1, warnings: 0, infos: 0, messages: [String(error)] }));
    }
  }
})();
