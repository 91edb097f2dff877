// Runs the Khronos glTF-Validator (npm gltf-validator) over .glb files:
//   node gltf_validate.mjs NPM_PREFIX FILE.glb...
// Prints each file's counts and its first messages; exits 1 when any file has an
// error (warnings are reported, not failed).
import { readFileSync } from 'fs';
import { createRequire } from 'module';

const [prefix, ...files] = process.argv.slice(2);
const require = createRequire(prefix.replace(/\/?$/, '/') + 'node_modules/');
const validator = require('gltf-validator');
let failed = false;
for (const file of files) {
  const report = await validator.validateBytes(new Uint8Array(readFileSync(file)), { maxIssues: 100 });
  const i = report.issues;
  console.log(`${file}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
  for (const m of i.messages.slice(0, 20)) console.log(`  ${m.severity === 0 ? 'error' : 'note'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  if (i.numErrors > 0) failed = true;
}
process.exit(failed ? 1 : 0);
