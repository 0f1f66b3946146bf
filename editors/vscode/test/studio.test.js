// "MOP: Open Studio" end to end: the built extension, in Node with the
// stand-in for `vscode`, runs the command on an open program; it starts the
// workspace's `mopc studio FILE --no-browser` (the real one, from .venv),
// frames the page it serves in a panel beside the editor, and passes the
// cursor's line to the page; closing the panel stops the studio.
//
// Needs the repository's .venv with the studio's libraries (`make test`).

"use strict";

const { test, before } = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");

const vscode = require("./vscode-stand-in");
const { EXTENSION, ROOT, VENV_MOPC, spawned, workFolder, context } = require("./extension-harness");

const { standIn } = vscode;

const HAND = path.join(ROOT, "examples", "hand.body");
const PROGRAM = 'LOAD "hand.body"\nRESOLUTION 160, 120\n1, 48 ROTATE "PALM", 1, 90\n49, 96 ROTATE "PALM", 2, 30\n';

before(() => standIn.install());
const workspace = workFolder("mop-studio-", { "hand.body": HAND, "palm.mop": { text: PROGRAM } });

test("MOP: Open Studio starts mopc studio, shows its page beside the editor and tells it where the cursor is", async () => {
  assert.ok(fs.existsSync(VENV_MOPC), `${VENV_MOPC} is missing: run make test (it makes .venv)`);
  standIn.reset({ folders: [ROOT] });
  const extension = require(EXTENSION);
  const ctx = context();
  await extension.activate(ctx);
  const file = path.join(workspace(), "palm.mop");
  const doc = standIn.openDocument(file, "mop", PROGRAM);
  const editor = standIn.textEditor(doc, 0);
  standIn.state.activeTextEditor = editor;

  await vscode.commands.executeCommand("mop.openStudio");
  assert.deepEqual(standIn.state.errors, []);
  const studio = spawned.find((s) => s.args.includes("studio"));
  assert.equal(studio.command, VENV_MOPC);
  assert.deepEqual(studio.args, ["studio", file, "--no-browser"]);

  assert.equal(standIn.state.panels.length, 1);
  const [panel] = standIn.state.panels;
  assert.equal(panel.title, "Studio: palm.mop");
  assert.equal(panel.showOptions.viewColumn, vscode.ViewColumn.Beside);
  assert.equal(panel.options.enableScripts, true);
  const address = /<iframe id="studio" src="(http:\/\/127\.0\.0\.1:\d+\/)"/.exec(panel.webview.html)[1];
  assert.match(panel.webview.html, new RegExp(`frame-src ${address.replace(/\/$/, "")};`));

  // The page the panel frames is the studio's, for this program.
  const page = await fetch(address);
  assert.equal(page.status, 200);
  assert.match(await page.text(), /<title>MOP studio<\/title>/);
  const film = await (await fetch(`${address}api/film`)).json();
  assert.deepEqual([film.name, film.frames, film.width, film.height], ["palm.mop", 96, 160, 120]);

  standIn.moveCursor(editor, 3);
  assert.deepEqual(panel.posted, [{ type: "cursor", line: 4 }]);
  // Another file's cursor is not this studio's business.
  standIn.moveCursor(standIn.textEditor(standIn.textDocument(path.join(workspace(), "other.mop"), "mop", ""), 0), 0);
  assert.equal(panel.posted.length, 1);

  panel.dispose();
  const ended = await studio.exited;
  assert.deepEqual(ended, { code: 130, signal: null }); // stopped by SIGINT, as Ctrl-C stops it
  await extension.deactivate();
  ctx.subscriptions.forEach((s) => s.dispose());
});

test("the command refuses an editor that holds no saved .mop file", async () => {
  standIn.reset({ folders: [ROOT] });
  const extension = require(EXTENSION);
  const ctx = context();
  await extension.activate(ctx);
  standIn.state.activeTextEditor = undefined;
  await vscode.commands.executeCommand("mop.openStudio");
  assert.deepEqual(standIn.state.errors, ["MOP: Open Studio shows a saved MOP program: open a .mop file first."]);
  assert.equal(standIn.state.panels.length, 0);
  await extension.deactivate();
  ctx.subscriptions.forEach((s) => s.dispose());
});
