// The MOP extension: finds and starts the language server (`mopc lsp`) for
// .mop programs and .body files. Everything the editor shows besides
// highlighting comes from it.
//
// The server is looked for as users of Python tools expect: the setting
// mop.server.command, else the workspace's .venv, else mopc on PATH.
// `findServer` makes that choice from plain values so that it can be tested
// without an editor; `activate` only feeds it the editor's.

import * as fs from "fs";
import * as path from "path";
import * as vscode from "vscode";
import { LanguageClient, LanguageClientOptions, ServerOptions, TransportKind } from "vscode-languageclient/node";
import { openStudio } from "./studio";

export const SETTING = "mop.server.command";

export type Found = { command: string; args: string[]; from: "setting" | "venv" | "path" };
export type NotFound = { error: string };

function isExecutable(file: string): boolean {
  try {
    fs.accessSync(file, fs.constants.X_OK);
    return fs.statSync(file).isFile();
  } catch {
    return false;
  }
}

/** The place of mopc inside a virtual environment. */
function venvMopc(folder: string, platform: NodeJS.Platform): string {
  return platform === "win32"
    ? path.join(folder, ".venv", "Scripts", "mopc.exe")
    : path.join(folder, ".venv", "bin", "mopc");
}

function onPath(env: NodeJS.ProcessEnv, platform: NodeJS.Platform): string | undefined {
  const dirs = (env.PATH ?? env.Path ?? "").split(platform === "win32" ? ";" : ":").filter((d) => d !== "");
  const names = platform === "win32"
    ? (env.PATHEXT ?? ".EXE;.CMD;.BAT").split(";").filter((e) => e !== "").map((e) => "mopc" + e.toLowerCase())
    : ["mopc"];
  for (const dir of dirs) {
    for (const name of names) {
      const file = path.join(dir, name);
      if (isExecutable(file)) {
        return file;
      }
    }
  }
  return undefined;
}

/**
 * The language server's command line: the setting if it is set, else the
 * first workspace folder's .venv/bin/mopc, else mopc on PATH; otherwise an
 * error that says what was tried and names the setting.
 */
export function findServer(
  setting: readonly string[] | undefined,
  folders: readonly string[],
  env: NodeJS.ProcessEnv,
  platform: NodeJS.Platform = process.platform,
): Found | NotFound {
  if (setting !== undefined && setting.length > 0) {
    if (setting[0].trim() === "") {
      return { error: `MOP: the setting ${SETTING} starts with an empty command; it should be like ["mopc", "lsp"].` };
    }
    return { command: setting[0], args: setting.slice(1), from: "setting" };
  }
  for (const folder of folders) {
    const file = venvMopc(folder, platform);
    if (isExecutable(file)) {
      return { command: file, args: ["lsp"], from: "venv" };
    }
  }
  const file = onPath(env, platform);
  if (file !== undefined) {
    return { command: file, args: ["lsp"], from: "path" };
  }
  const venv = platform === "win32" ? ".venv\\Scripts\\mopc.exe" : ".venv/bin/mopc";
  return {
    error:
      `MOP: cannot find the language server. The setting ${SETTING} is not set, no workspace folder has ` +
      `${venv}, and mopc is not on PATH. Install MOP (pip install mop-lang) in the workspace's .venv or ` +
      `on PATH, or set ${SETTING} to its command line, like ["/path/to/mopc", "lsp"].`,
  };
}

/** What the language client starts: the command as found, on stdio (the client appends --stdio). */
export function serverOptions(found: Found, cwd: string | undefined): ServerOptions {
  return { command: found.command, args: found.args, transport: TransportKind.stdio, options: cwd ? { cwd } : {} };
}

let client: LanguageClient | undefined;

function workspaceFolders(): string[] {
  return (vscode.workspace.workspaceFolders ?? []).filter((f) => f.uri.scheme === "file").map((f) => f.uri.fsPath);
}

async function start(): Promise<void> {
  const setting = vscode.workspace.getConfiguration("mop").get<string[]>("server.command", []);
  const folders = workspaceFolders();
  const found = findServer(setting, folders, process.env);
  if ("error" in found) {
    void vscode.window.showErrorMessage(found.error);
    return;
  }
  const clientOptions: LanguageClientOptions = {
    documentSelector: [
      { scheme: "file", language: "mop" },
      { scheme: "untitled", language: "mop" },
      { scheme: "file", language: "mop-body" },
    ],
  };
  // The client reads its trace level from the setting mop.trace.server itself (its id is "mop").
  client = new LanguageClient("mop", "MOP language server", serverOptions(found, folders[0]), clientOptions);
  try {
    await client.start();
  } catch (err) {
    client = undefined;
    const line = [found.command, ...found.args].join(" ");
    void vscode.window.showErrorMessage(
      `MOP: cannot start the language server with "${line}" (${String(err)}). ` +
        `See the output "MOP language server"; install MOP (pip install mop-lang), or set ${SETTING}.`,
    );
  }
}

async function stop(): Promise<void> {
  const running = client;
  client = undefined;
  if (running !== undefined) {
    await running.stop();
  }
}

/** "MOP: Open Studio": the studio of the active .mop file, beside it. */
async function studioCommand(): Promise<void> {
  const editor = vscode.window.activeTextEditor;
  const doc = editor?.document;
  if (doc === undefined || doc.uri.scheme !== "file" || !doc.fileName.endsWith(".mop")) {
    void vscode.window.showErrorMessage("MOP: Open Studio shows a saved MOP program: open a .mop file first.");
    return;
  }
  const setting = vscode.workspace.getConfiguration("mop").get<string[]>("server.command", []);
  const folders = workspaceFolders();
  const found = findServer(setting, folders, process.env);
  if ("error" in found) {
    void vscode.window.showErrorMessage(found.error);
    return;
  }
  try {
    await openStudio(found, doc.fileName, folders[0]);
  } catch (err) {
    void vscode.window.showErrorMessage(`MOP: cannot open the studio (${String(err)}). ` +
      "It needs the studio's libraries: pip install 'mop-lang[studio]'.");
  }
}

export async function activate(context: vscode.ExtensionContext): Promise<void> {
  context.subscriptions.push(
    vscode.commands.registerCommand("mop.openStudio", studioCommand),
    vscode.commands.registerCommand("mop.restartServer", async () => {
      await stop();
      await start();
    }),
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (event.affectsConfiguration(SETTING)) {
        await stop();
        await start();
      }
    }),
  );
  await start();
}

export async function deactivate(): Promise<void> {
  await stop();
}
