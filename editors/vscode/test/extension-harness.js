// What the end-to-end tests of the built extension share: where the
// extension, the repository and its .venv's mopc are; a record of every
// process the extension spawns, as it spawned it; a temporary folder holding
// a test's files; and the context VS Code passes to activate().
//
// Not a test file itself: `npm test` names the test files it runs.

"use strict";

const { before, after } = require("node:test");
const childProcess = require("node:child_process");
const fs = require("node:fs");
const os = require("node:os");
const path = require("node:path");

const EXTENSION = path.resolve(__dirname, "..", "dist", "extension.js");
const ROOT = path.resolve(__dirname, "..", "..", "..");
const VENV_MOPC = path.join(ROOT, ".venv", process.platform === "win32" ? "Scripts\\mopc.exe" : "bin/mopc");

// child_process.spawn as it was before any recording, to start a process by hand.
const realSpawn = childProcess.spawn;
// Every process spawned since the harness was loaded: { command, args, options, exited }.
const spawned = [];
childProcess.spawn = function (command, args, options) {
  const child = realSpawn.call(this, command, args, options);
  const exited = new Promise((resolve) => child.on("exit", (code, signal) => resolve({ code, signal })));
  spawned.push({ command, args: [...args], options, exited });
  return child;
};

/**
 * A temporary folder for the tests of this file, made before them with
 * `files` (name → the path of a file to copy, or { text } to write) and
 * removed after them. Returns a function that gives its path.
 */
function workFolder(prefix, files) {
  let folder;
  before(() => {
    folder = fs.mkdtempSync(path.join(os.tmpdir(), prefix));
    for (const [name, from] of Object.entries(files)) {
      if (typeof from === "string") {
        fs.copyFileSync(from, path.join(folder, name));
      } else {
        fs.writeFileSync(path.join(folder, name), from.text);
      }
    }
  });
  after(() => fs.rmSync(folder, { recursive: true, force: true }));
  return () => folder;
}

/** The ExtensionContext activate() is given. */
function context() {
  return { subscriptions: [], extensionPath: path.resolve(__dirname, ".."), extensionUri: undefined };
}

module.exports = { EXTENSION, ROOT, VENV_MOPC, realSpawn, spawned, workFolder, context };
