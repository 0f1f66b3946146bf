// The built extension end to end: dist/extension.js, with the real
// vscode-languageclient inside, is loaded in Node with a stand-in for the
// `vscode` module and activated on a workspace whose folder is this
// repository, so it finds the server where users of Python tools keep it,
// in the workspace's .venv. The real client starts that server, opens a
// program with an error, and gets its diagnostics; deactivating shuts the
// server down. Then the exact command line the extension had the client
// spawn is started again by hand and spoken to over stdio.
//
// Needs the repository's .venv (`make test` makes it) and `npm run build`.

"use strict";

const { test, before } = require("node:test");
const assert = require("node:assert/strict");
const fs = require("node:fs");
const path = require("node:path");
const { pathToFileURL } = require("node:url");

const vscode = require("./vscode-stand-in");
const { EXTENSION, ROOT, VENV_MOPC, realSpawn, spawned, workFolder, context } = require("./extension-harness");

const { standIn } = vscode;

const FINGER = path.join(ROOT, "tests", "golden", "_bodies", "finger.body");
const PROGRAM = 'LOAD "finger.body"\n1, 5 ROTATE "PALMM", 1, 3\n';

before(() => standIn.install());
const workspace = workFolder("mop-e2e-", { "finger.body": FINGER });

test("the extension starts the workspace's .venv/bin/mopc with the real language client and gets diagnostics", async () => {
  assert.ok(fs.existsSync(VENV_MOPC), `${VENV_MOPC} is missing: run make test (it makes .venv)`);
  // Verbose tracing, as the setting mop.trace.server and a channel at log level Trace ask.
  standIn.reset({ folders: [ROOT], settings: { "mop.trace.server": "verbose" }, logLevel: standIn.LogLevel.Trace });
  const extension = require(EXTENSION);
  const ctx = context();
  await extension.activate(ctx);
  assert.deepEqual(standIn.state.errors, []);

  assert.equal(spawned.length, 1);
  const [server] = spawned;
  assert.equal(server.command, VENV_MOPC);
  assert.deepEqual(server.args, ["lsp", "--stdio"]);
  assert.equal(server.options.cwd, ROOT);

  const file = path.join(workspace(), "palm.mop");
  standIn.openDocument(file, "mop", PROGRAM);
  const [d] = await standIn.diagnosticsOf(pathToFileURL(file));
  assert.equal(d.message, "unknown object 'PALMM'; did you mean 'PALM'?");
  assert.equal(d.severity, vscode.DiagnosticSeverity.Error);
  assert.deepEqual([d.range.start.line, d.range.start.character, d.range.end.line, d.range.end.character],
    [1, 12, 1, 19]);
  const kinds = new Set(standIn.state.providers.map((p) => p.kind));
  for (const kind of ["registerHoverProvider", "registerCodeActionsProvider", "registerFoldingRangeProvider",
    "registerDocumentLinkProvider", "registerDefinitionProvider"]) {
    assert.ok(kinds.has(kind), `the client registered no ${kind}`);
  }

  await extension.deactivate();
  ctx.subscriptions.forEach((s) => s.dispose());
  assert.deepEqual(await server.exited, { code: 0, signal: null });
  const channel = standIn.state.channels.get("MOP language server");
  const trace = channel.lines.join("\n");
  assert.match(trace, /Sending request 'initialize - \(0\)'\.\s+Params: \{/);
  assert.match(trace, /Received notification 'textDocument\/publishDiagnostics'/);
  assert.match(trace, /Sending request 'shutdown/);
});

// ---------------------------------------------------------------- the same command line, by hand

function frame(message) {
  const body = Buffer.from(JSON.stringify({ jsonrpc: "2.0", ...message }), "utf8");
  return Buffer.concat([Buffer.from(`Content-Length: ${body.length}\r\n\r\n`, "ascii"), body]);
}

/** The messages a server writes, one at a time, as they are complete. */
function reader(stream) {
  let buffer = Buffer.alloc(0);
  const waiting = [];
  const ready = [];
  stream.on("data", (chunk) => {
    buffer = Buffer.concat([buffer, chunk]);
    for (;;) {
      const end = buffer.indexOf("\r\n\r\n");
      if (end < 0) {
        break;
      }
      const length = Number(/Content-Length: (\d+)/i.exec(buffer.subarray(0, end).toString("ascii"))[1]);
      if (buffer.length < end + 4 + length) {
        break;
      }
      const message = JSON.parse(buffer.subarray(end + 4, end + 4 + length).toString("utf8"));
      buffer = buffer.subarray(end + 4 + length);
      (waiting.length ? waiting.shift() : (m) => ready.push(m))(message);
    }
  });
  const next = () => (ready.length ? Promise.resolve(ready.shift()) : new Promise((resolve) => waiting.push(resolve)));
  return async (test) => {
    for (;;) {
      const message = await next();
      if (test(message)) {
        return message;
      }
    }
  };
}

test("exactly the command line the extension gave the client serves initialize, didOpen, diagnostics, shutdown and exit", async () => {
  assert.equal(spawned.length, 1, "the test above records the command line");
  const { command, args, options } = spawned[0];
  const server = realSpawn(command, args, { cwd: options.cwd, stdio: ["pipe", "pipe", "inherit"] });
  const exited = new Promise((resolve) => server.on("exit", (code, signal) => resolve({ code, signal })));
  const until = reader(server.stdout);
  const uri = pathToFileURL(path.join(workspace(), "palm.mop")).href;

  server.stdin.write(frame({ id: 1, method: "initialize",
    params: { processId: process.pid, rootUri: pathToFileURL(ROOT).href, capabilities: {} } }));
  const init = await until((m) => m.id === 1);
  assert.equal(init.result.serverInfo.name, "mop-lsp");
  assert.ok(init.result.capabilities.codeActionProvider);
  server.stdin.write(frame({ method: "initialized", params: {} }));
  server.stdin.write(frame({ method: "textDocument/didOpen",
    params: { textDocument: { uri, languageId: "mop", version: 1, text: PROGRAM } } }));
  const published = await until((m) => m.method === "textDocument/publishDiagnostics" && m.params.uri === uri);
  assert.deepEqual(published.params.diagnostics.map((d) => d.message), ["unknown object 'PALMM'; did you mean 'PALM'?"]);
  server.stdin.write(frame({ id: 2, method: "shutdown" }));
  assert.equal((await until((m) => m.id === 2)).result, null);
  server.stdin.write(frame({ method: "exit" }));
  assert.deepEqual(await exited, { code: 0, signal: null });
});
