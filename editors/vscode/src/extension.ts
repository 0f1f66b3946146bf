// The MOP extension: starts the language server (`mopc lsp` unless the
// `mop.server.command` setting says otherwise) for .mop programs and .body
// files. Everything the editor shows besides highlighting comes from it.

import * as vscode from "vscode";
import { LanguageClient, LanguageClientOptions, ServerOptions, TransportKind } from "vscode-languageclient/node";

let client: LanguageClient | undefined;

function serverCommand(): string[] {
  return vscode.workspace.getConfiguration("mop").get<string[]>("server.command", ["mopc", "lsp"]);
}

async function start(): Promise<void> {
  const command = serverCommand();
  if (command.length === 0 || command[0].trim() === "") {
    void vscode.window.showErrorMessage("MOP: the setting mop.server.command is empty; it should be like [\"mopc\", \"lsp\"].");
    return;
  }
  const serverOptions: ServerOptions = {
    command: command[0],
    args: command.slice(1),
    transport: TransportKind.stdio,
  };
  const clientOptions: LanguageClientOptions = {
    documentSelector: [
      { scheme: "file", language: "mop" },
      { scheme: "untitled", language: "mop" },
      { scheme: "file", language: "mop-body" },
    ],
  };
  client = new LanguageClient("mop", "MOP language server", serverOptions, clientOptions);
  try {
    await client.start();
  } catch (err) {
    client = undefined;
    void vscode.window.showErrorMessage(
      `MOP: cannot start the language server with "${command.join(" ")}" (${String(err)}). ` +
        "Install MOP so that mopc is on PATH, or set mop.server.command.",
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

export async function activate(context: vscode.ExtensionContext): Promise<void> {
  context.subscriptions.push(
    vscode.commands.registerCommand("mop.restartServer", async () => {
      await stop();
      await start();
    }),
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (event.affectsConfiguration("mop.server.command")) {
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
