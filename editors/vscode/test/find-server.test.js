// Where the built extension looks for the language server, in order: the
// setting mop.server.command, the workspace's .venv/bin/mopc, mopc on PATH;
// and, when none is there, an error that names the setting. Checked on
// findServer (exported by dist/extension.js) with made-up workspaces and
// PATHs, and through activate, on what it shows and what it spawns.

"use strict";

const { test, before, after, beforeEach } = require("node:test");
const assert = require("node:assert/strict");
const childProcess = require("node:child_process");
const fs = require("node:fs");
const os = require("node:os");
const path = require("node:path");

const { standIn } = require("./vscode-stand-in");

const EXTENSION = path.resolve(__dirname, "..", "dist", "extension.js");

const spawned = [];
const realSpawn = childProcess.spawn;
childProcess.spawn = function (command, args, options) {
  spawned.push({ command, args: [...args] });
  return realSpawn.call(this, command, args, options);
};

let top;
let extension;
before(() => {
  standIn.install();
  extension = require(EXTENSION);
  top = fs.mkdtempSync(path.join(os.tmpdir(), "mop-find-"));
});
after(() => fs.rmSync(top, { recursive: true, force: true }));
beforeEach(() => {
  spawned.length = 0;
});

let made = 0;
/** A folder, with an executable mopc at `where` inside it if given. */
function folder(where, { executable = true } = {}) {
  const dir = path.join(top, `f${made++}`);
  fs.mkdirSync(dir);
  if (where !== undefined) {
    const file = path.join(dir, where);
    fs.mkdirSync(path.dirname(file), { recursive: true });
    fs.writeFileSync(file, "#!/bin/sh\nexit 0\n", { mode: executable ? 0o755 : 0o644 });
  }
  return dir;
}

test("the setting comes first, then the workspace's .venv, then PATH", { skip: process.platform === "win32" }, () => {
  const workspace = folder(".venv/bin/mopc");
  const bin = folder("mopc");
  const env = { PATH: [folder(), bin].join(path.delimiter) };
  const setting = ["/opt/mop/bin/mopc", "lsp", "--log"];

  assert.deepEqual(extension.findServer(setting, [workspace], env),
    { command: "/opt/mop/bin/mopc", args: ["lsp", "--log"], from: "setting" });
  assert.deepEqual(extension.findServer([], [workspace], env),
    { command: path.join(workspace, ".venv", "bin", "mopc"), args: ["lsp"], from: "venv" });
  assert.deepEqual(extension.findServer(undefined, [folder(), workspace], env),
    { command: path.join(workspace, ".venv", "bin", "mopc"), args: ["lsp"], from: "venv" },
    "the first folder that has one");
  assert.deepEqual(extension.findServer([], [folder()], env),
    { command: path.join(bin, "mopc"), args: ["lsp"], from: "path" });
  assert.deepEqual(extension.findServer([], [folder(".venv/bin/mopc", { executable: false })], env),
    { command: path.join(bin, "mopc"), args: ["lsp"], from: "path" }, "a mopc that cannot run is passed over");
});

test("with nothing found, the error says what was tried and names the setting", () => {
  const found = extension.findServer([], [folder()], { PATH: folder() });
  assert.deepEqual(Object.keys(found), ["error"]);
  assert.match(found.error, /mop\.server\.command/);
  assert.match(found.error, /\.venv/);
  assert.match(found.error, /PATH/);
  assert.match(found.error, /pip install mop-lang/);
  const blank = extension.findServer([" "], [], {});
  assert.match(blank.error, /^MOP: the setting mop\.server\.command starts with an empty command/);
});

test("server options: the command found, on stdio, in the workspace folder", () => {
  const options = extension.serverOptions({ command: "/x/mopc", args: ["lsp"], from: "venv" }, "/w");
  assert.deepEqual(options, { command: "/x/mopc", args: ["lsp"], transport: 0, options: { cwd: "/w" } });
});

test("activate with no server anywhere shows the error naming the setting and starts nothing", async () => {
  const saved = process.env.PATH;
  process.env.PATH = folder();
  try {
    standIn.reset({ folders: [folder()] });
    await extension.activate({ subscriptions: [] });
  } finally {
    process.env.PATH = saved;
  }
  assert.equal(spawned.length, 0);
  assert.equal(standIn.state.errors.length, 1);
  assert.match(standIn.state.errors[0], /^MOP: cannot find the language server\. The setting mop\.server\.command/);
  await extension.deactivate();
});

test("activate takes the setting over the workspace's .venv, and says so when it cannot start", async () => {
  const missing = path.join(folder(), "no-such-mopc");
  standIn.reset({ folders: [folder(".venv/bin/mopc")], settings: { "mop.server.command": [missing, "lsp"] } });
  await extension.activate({ subscriptions: [] });
  assert.deepEqual(spawned, [{ command: missing, args: ["lsp", "--stdio"] }]);
  const ours = standIn.state.errors.filter((e) => e.startsWith("MOP: "));
  assert.equal(ours.length, 1);
  assert.ok(ours[0].startsWith(`MOP: cannot start the language server with "${missing} lsp"`), ours[0]);
  assert.match(ours[0], /mop\.server\.command/);
  await extension.deactivate();
});
