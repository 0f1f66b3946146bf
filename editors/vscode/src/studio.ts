// "MOP: Open Studio": the studio of the active program (`mopc studio FILE
// --no-browser`, docs/studio.md) in a panel beside the editor. The panel
// frames the page the studio serves on 127.0.0.1; moving the cursor onto a
// statement tells the page, which highlights the statement's bar and moves
// the playhead to its frames. Closing the panel stops the studio.
//
// `studioCommand` and `studioAddress` are plain functions so that they can be
// tested without an editor; `openStudio` only feeds them the editor's values.

import * as childProcess from "child_process";
import * as path from "path";
import * as vscode from "vscode";
import type { Found } from "./extension";

/** The studio's command line, from the language server's: `lsp` becomes `studio FILE --no-browser`. */
export function studioCommand(found: Found, file: string): { command: string; args: string[] } {
  const at = found.args.lastIndexOf("lsp");
  const before = at >= 0 ? found.args.slice(0, at) : found.args;
  return { command: found.command, args: [...before, "studio", file, "--no-browser"] };
}

/** The address in the studio's first line (`studio: http://127.0.0.1:PORT/ …`), if it is there. */
export function studioAddress(output: string): string | undefined {
  return /^studio: (http:\/\/127\.0\.0\.1:\d+\/)/m.exec(output)?.[1];
}

/** The panel's page: the studio's page in a frame, and the cursor's line passed on to it. */
export function panelHtml(address: string, nonce: string): string {
  const origin = address.replace(/\/$/, "");
  return `<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; frame-src ${origin}; script-src 'nonce-${nonce}'; style-src 'unsafe-inline';">
<style>html, body, iframe { margin: 0; padding: 0; border: 0; width: 100%; height: 100vh; overflow: hidden; }</style>
</head>
<body>
<iframe id="studio" src="${address}" title="MOP studio"></iframe>
<script nonce="${nonce}">
  const studio = document.getElementById("studio");
  window.addEventListener("message", (e) => {
    if (e.data && e.data.type === "cursor") studio.contentWindow.postMessage(e.data, "${origin}");
  });
</script>
</body>
</html>`;
}

function nonce(): string {
  let out = "";
  for (let i = 0; i < 32; i++) out += "abcdefghijklmnopqrstuvwxyz0123456789"[Math.floor(Math.random() * 36)];
  return out;
}

/** Start the studio of `file` and show it beside the editor; resolves to the panel once the page is there. */
export async function openStudio(found: Found, file: string, cwd: string | undefined): Promise<vscode.WebviewPanel> {
  const { command, args } = studioCommand(found, file);
  const child = childProcess.spawn(command, args, { cwd: cwd ?? path.dirname(file), stdio: ["ignore", "pipe", "pipe"] });
  let output = "";
  let errors = "";
  child.stderr?.on("data", (chunk) => { errors += String(chunk); });
  const address = await new Promise<string>((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error("mopc studio did not say its address within 60 s")), 60_000);
    child.stdout?.on("data", (chunk) => {
      output += String(chunk);
      const found = studioAddress(output);
      if (found !== undefined) {
        clearTimeout(timer);
        resolve(found);
      }
    });
    child.on("error", (err) => { clearTimeout(timer); reject(err); });
    child.on("exit", (code) => {
      clearTimeout(timer);
      reject(new Error(`mopc studio ended (exit status ${code}): ${errors.trim()}`));
    });
  });
  const panel = vscode.window.createWebviewPanel("mop.studio", `Studio: ${path.basename(file)}`,
    { viewColumn: vscode.ViewColumn.Beside, preserveFocus: true },
    { enableScripts: true, retainContextWhenHidden: true });
  panel.webview.html = panelHtml(address, nonce());
  const selections = vscode.window.onDidChangeTextEditorSelection((e) => {
    if (e.textEditor.document.uri.fsPath === file && e.selections.length > 0) {
      void panel.webview.postMessage({ type: "cursor", line: e.selections[0].active.line + 1 });
    }
  });
  panel.onDidDispose(() => {
    selections.dispose();
    child.kill("SIGINT");
  });
  return panel;
}
