// Validates glTF files with the Khronos glTF-Validator: prints each message and the counts,
// exits 1 if any file has an error (warnings and infos are printed, not fatal); with
// --expect-errors, exits 1 unless every file has one (a check that the validator can fail).
// Exits 77 (ctest's skip code) where the gltf-validator package is not installed.
//   node tools/validate.mjs [--expect-errors] FILE.glb [FILE.glb ...]
import { readFile } from 'node:fs/promises';

let validator;
try {
  validator = (await import('gltf-validator')).default;
} catch (e) {
  console.log(`SKIP: the npm package gltf-validator is missing (scripts/setup.sh --test installs it): ${e.message}`);
  process.exit(77);
}
const expectErrors = process.argv.includes('--expect-errors');
let failed = false;
for (const file of process.argv.slice(2).filter((a) => a !== '--expect-errors')) {
  const report = await validator.validateBytes(new Uint8Array(await readFile(file)), {
    uri: file,
    maxIssues: 1000,
  });
  const { numErrors, numWarnings, numInfos, numHints } = report.issues;
  for (const m of report.issues.messages) {
    const severity = ['error', 'warning', 'info', 'hint'][m.severity] ?? m.severity;
    console.log(`${file}: ${severity} ${m.code} at ${m.pointer ?? m.offset ?? '-'}: ${m.message}`);
  }
  console.log(`${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints` +
              ` (glTF-Validator ${report.validatorVersion})`);
  if ((numErrors > 0) !== expectErrors) failed = true;
}
process.exit(failed ? 1 : 0);
