// `npm run package`: mop.vsix by vsce, failing when vsce warns. A warning
// (a manifest field missing, files that should not ship) is a fault to fix
// before it reaches users, so it stops the build as an error does.
//
// No repository is named in package.json, hence --allow-missing-repository;
// stdin is closed so that a y/N question of vsce's is answered no.

"use strict";

const { spawnSync } = require("node:child_process");
const path = require("node:path");

const vsce = path.join(path.dirname(require.resolve("@vscode/vsce/package.json")), "vsce");
const run = spawnSync(process.execPath,
  [vsce, "package", "--no-dependencies", "--allow-missing-repository", "-o", "mop.vsix"],
  { cwd: path.resolve(__dirname, ".."), stdio: ["ignore", "pipe", "pipe"], encoding: "utf8" });
process.stdout.write(run.stdout ?? "");
process.stderr.write(run.stderr ?? "");
if (run.status !== 0) {
  process.exit(run.status ?? 1);
}
if (/\bWARNING\b/.test(`${run.stdout}${run.stderr}`)) {
  console.error("vsce package warned (above): fix it, a warning fails the build");
  process.exit(1);
}
