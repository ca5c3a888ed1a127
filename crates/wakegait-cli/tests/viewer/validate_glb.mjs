// Validates every .glb under a folder with the Khronos glTF validator (npm gltf-validator).
// Usage: node validate_glb.mjs DIR   (exit 1 if any file has an error or none is found)
import { readFileSync, readdirSync, statSync } from "node:fs";
import { join } from "node:path";
import { createRequire } from "node:module";

const require = createRequire(process.env.NODE_MODULES_PARENT || import.meta.url);
const validator = require("gltf-validator");

function glbFiles(dir) {
  return readdirSync(dir).flatMap((f) => {
    const p = join(dir, f);
    return statSync(p).isDirectory() ? glbFiles(p) : f.endsWith(".glb") ? [p] : [];
  });
}

const files = glbFiles(process.argv[2]);
let errors = 0, warnings = 0;
for (const f of files) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(f)));
  const i = report.issues;
  errors += i.numErrors;
  warnings += i.numWarnings;
  if (i.numErrors > 0 || i.numWarnings > 0) {
    console.log(f, JSON.stringify(i.messages.slice(0, 5)));
  }
}
console.log(`gltf-validator ${validator.version()}: ${files.length} files, ${errors} errors, ${warnings} warnings`);
process.exit(files.length > 0 && errors === 0 ? 0 : 1);
