// Validates a .glb / .gltf file with the Khronos glTF validator and prints a one-line JSON summary
// {"errors": n, "warnings": n, "infos": n, "messages": [...]} on stdout.
// Exit code: 0 when there are no errors, 1 when the validator reports errors, 2 on usage errors.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const validator = require('gltf-validator');

const file = process.argv[2];
if (!file) {
  console.error('usage: node validate_gltf.mjs FILE.glb');
  process.exit(2);
}
const bytes = new Uint8Array(fs.readFileSync(file));
const report = await validator.validateBytes(bytes, {
  uri: path.basename(file),
  maxIssues: 100,
  externalResourceFunction: (uri) =>
    new Promise((resolve, reject) => {
      fs.readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)), (err, data) =>
        err ? reject(err.toString()) : resolve(new Uint8Array(data)));
    }),
});
const issues = report.issues;
const summary = {
  errors: issues.numErrors,
  warnings: issues.numWarnings,
  infos: issues.numInfos,
  messages: issues.messages.map((m) => `${m.severity}:${m.code}:${m.pointer ?? ''}:${m.message}`),
};
console.log(JSON.stringify(summary));
process.exit(issues.numErrors > 0 ? 1 : 0);
