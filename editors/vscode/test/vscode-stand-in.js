// A stand-in for the `vscode` module, so that the built extension
// (dist/extension.js, with the real vscode-languageclient bundled inside) can
// be loaded and activated in plain Node. It gives what the extension and the
// language client touch on the way from activation to diagnostics and back
// to shutdown, and records what they do with it: messages shown, providers
// registered, diagnostics set, lines logged. A member of a namespace
// (workspace, window, languages, commands, env) that it does not provide
// throws, naming it, rather than quietly doing nothing. (The bundle copies the
// module's top level when it loads, so a missing class there shows as
// undefined instead.)
//
// `install()` makes require("vscode") return this module; `reset()` gives
// each test a fresh editor state (folders, settings, open documents).

"use strict";

const Module = require("node:module");
const path = require("node:path");
const { pathToFileURL, fileURLToPath } = require("node:url");

// ---------------------------------------------------------------- small values

class Disposable {
  constructor(fn) {
    this._fn = fn;
  }
  static from(...items) {
    return new Disposable(() => items.forEach((d) => d && d.dispose && d.dispose()));
  }
  dispose() {
    if (this._fn) {
      this._fn();
      this._fn = undefined;
    }
  }
}

class EventEmitter {
  constructor() {
    this._listeners = new Set();
    this.event = (listener, thisArg, disposables) => {
      const bound = thisArg ? listener.bind(thisArg) : listener;
      this._listeners.add(bound);
      const d = new Disposable(() => this._listeners.delete(bound));
      if (Array.isArray(disposables)) {
        disposables.push(d);
      }
      return d;
    };
  }
  fire(value) {
    for (const listener of [...this._listeners]) {
      listener(value);
    }
  }
  dispose() {
    this._listeners.clear();
  }
}

class Uri {
  constructor(scheme, fsPath) {
    this.scheme = scheme;
    this.fsPath = fsPath;
    this.path = fsPath;
  }
  static file(p) {
    return new Uri("file", path.resolve(p));
  }
  static parse(text) {
    if (text.startsWith("file:")) {
      return new Uri("file", fileURLToPath(text));
    }
    const scheme = text.slice(0, text.indexOf(":"));
    return new Uri(scheme, text.slice(scheme.length + 1));
  }
  toString() {
    return this.scheme === "file" ? pathToFileURL(this.fsPath).href : `${this.scheme}:${this.fsPath}`;
  }
  toJSON() {
    return this.toString();
  }
}

class Position {
  constructor(line, character) {
    this.line = line;
    this.character = character;
  }
}

class Range {
  constructor(a, b, c, d) {
    if (a instanceof Position) {
      this.start = a;
      this.end = b;
    } else {
      this.start = new Position(a, b);
      this.end = new Position(c, d);
    }
  }
}

class Diagnostic {
  constructor(range, message, severity) {
    this.range = range;
    this.message = message;
    this.severity = severity;
  }
}

class CancellationError extends Error {}

class CancellationTokenSource {
  constructor() {
    const emitter = new EventEmitter();
    this.token = { isCancellationRequested: false, onCancellationRequested: emitter.event };
    this._emitter = emitter;
  }
  cancel() {
    this.token.isCancellationRequested = true;
    this._emitter.fire();
  }
  dispose() {}
}

class CodeActionKind {
  constructor(value) {
    this.value = value;
  }
  append(part) {
    return new CodeActionKind(this.value ? `${this.value}.${part}` : part);
  }
  contains(other) {
    return this.value === other.value || other.value.startsWith(this.value + ".");
  }
  intersects(other) {
    return this.contains(other) || other.contains(this);
  }
}
CodeActionKind.Empty = new CodeActionKind("");
for (const [name, value] of [["QuickFix", "quickfix"], ["Refactor", "refactor"], ["RefactorExtract", "refactor.extract"],
  ["RefactorInline", "refactor.inline"], ["RefactorMove", "refactor.move"], ["RefactorRewrite", "refactor.rewrite"],
  ["Source", "source"], ["SourceOrganizeImports", "source.organizeImports"], ["SourceFixAll", "source.fixAll"],
  ["Notebook", "notebook"]]) {
  CodeActionKind[name] = new CodeActionKind(value);
}

// The language client defines subclasses of these when it loads; the flow
// under test never makes one, so they only need to exist.
const subclassed = {};
for (const name of ["CallHierarchyItem", "CodeAction", "CodeLens", "CompletionItem", "DocumentLink", "InlayHint",
  "SymbolInformation", "TypeHierarchyItem"]) {
  subclassed[name] = { [name]: class {} }[name];
}

const ViewColumn = { Active: -1, Beside: -2, One: 1, Two: 2, Three: 3 };

/** A webview panel: the html it was given and the messages posted to it. */
function webviewPanel(viewType, title, showOptions, options) {
  const disposed = new EventEmitter();
  const panel = {
    viewType,
    title,
    showOptions,
    options,
    posted: [],
    webview: {
      html: "",
      postMessage(message) {
        panel.posted.push(message);
        return Promise.resolve(true);
      },
    },
    onDidDispose: disposed.event,
    dispose() {
      disposed.fire();
    },
  };
  state.panels.push(panel);
  return panel;
}

/** An editor whose cursor is on `line` (0-based) of a document. */
function textEditor(doc, line) {
  const at = new Position(line, 0);
  return { document: doc, selection: { active: at, anchor: at }, selections: [{ active: at, anchor: at }] };
}

/** Move an editor's cursor, as the user does: the selection event fires. */
function moveCursor(editor, line) {
  const at = new Position(line, 0);
  editor.selection = { active: at, anchor: at };
  editor.selections = [editor.selection];
  state.selectionChanged.fire({ textEditor: editor, selections: editor.selections });
}

const LogLevel = { Off: 0, Trace: 1, Debug: 2, Info: 3, Warning: 4, Error: 5 };
const DiagnosticSeverity = { Error: 0, Warning: 1, Information: 2, Hint: 3 };

// ---------------------------------------------------------------- the editor's state

const state = {};

function reset({ folders = [], settings = {}, logLevel = LogLevel.Info } = {}) {
  state.folders = folders.map((f, index) => ({ uri: Uri.file(f), name: path.basename(f), index }));
  state.settings = { ...settings };
  state.logLevel = logLevel;
  state.documents = [];
  state.errors = [];
  state.messages = [];
  state.commands = new Map();
  state.providers = [];
  state.diagnostics = new Map();
  state.diagnosticsChanged = new EventEmitter();
  state.channels = new Map();
  state.opened = new EventEmitter();
  state.closed = new EventEmitter();
  state.configurationChanged = new EventEmitter();
  state.activeTextEditor = undefined;
  state.selectionChanged = new EventEmitter();
  state.panels = [];
}
reset();

function outputChannel(name) {
  const lines = [];
  const log = (level) => (message) => lines.push(`[${level}] ${message}`);
  const channel = {
    name,
    lines,
    get logLevel() {
      return state.logLevel;
    },
    onDidChangeLogLevel: new EventEmitter().event,
    append: (text) => lines.push(text),
    appendLine: (text) => lines.push(text),
    replace: (text) => lines.splice(0, lines.length, text),
    trace: log("trace"),
    debug: log("debug"),
    info: log("info"),
    warn: log("warn"),
    error: log("error"),
    clear: () => lines.splice(0, lines.length),
    show() {},
    hide() {},
    dispose() {},
  };
  state.channels.set(name, channel);
  return channel;
}

function configuration(section) {
  return {
    get(key, fallback) {
      const full = section ? `${section}.${key}` : key;
      return Object.prototype.hasOwnProperty.call(state.settings, full) ? state.settings[full] : fallback;
    },
    has(key) {
      return Object.prototype.hasOwnProperty.call(state.settings, section ? `${section}.${key}` : key);
    },
    inspect() {
      return undefined;
    },
    update() {
      return Promise.resolve();
    },
  };
}

function diagnosticCollection(name) {
  return {
    name,
    set(uri, diagnostics) {
      state.diagnostics.set(uri.toString(), diagnostics ?? []);
      state.diagnosticsChanged.fire(uri.toString());
    },
    delete(uri) {
      state.diagnostics.delete(uri.toString());
    },
    clear() {
      state.diagnostics.clear();
    },
    get(uri) {
      return state.diagnostics.get(uri.toString());
    },
    forEach() {},
    dispose() {},
  };
}

/** A text document as the language client reads it. */
function textDocument(file, languageId, text) {
  const uri = Uri.file(file);
  const lines = text.split("\n");
  return {
    uri,
    fileName: uri.fsPath,
    languageId,
    version: 1,
    isClosed: false,
    isDirty: false,
    isUntitled: false,
    eol: 1,
    lineCount: lines.length,
    getText: () => text,
    positionAt(offset) {
      const before = text.slice(0, offset).split("\n");
      return new Position(before.length - 1, before[before.length - 1].length);
    },
    offsetAt(position) {
      return lines.slice(0, position.line).reduce((n, l) => n + l.length + 1, 0) + position.character;
    },
  };
}

function openDocument(file, languageId, text) {
  const doc = textDocument(file, languageId, text);
  state.documents.push(doc);
  state.opened.fire(doc);
  return doc;
}

function matches(selector, doc) {
  const filters = Array.isArray(selector) ? selector : [selector];
  return filters.some((f) => typeof f === "string" ? f === doc.languageId
    : (f.language === undefined || f.language === doc.languageId) && (f.scheme === undefined || f.scheme === doc.uri.scheme)
      && f.pattern === undefined && f.notebookType === undefined)
    ? 10 : 0;
}

// ---------------------------------------------------------------- namespaces

const neverFires = new EventEmitter().event;

/** A namespace that answers for its listed members, registers providers,
 * hands out events that never fire, and throws for anything else. */
function namespace(name, members) {
  return new Proxy(members, {
    get(target, prop) {
      if (typeof prop !== "string" || prop in target) {
        return target[prop];
      }
      if (prop.startsWith("register")) {
        return (...args) => {
          state.providers.push({ kind: prop, args });
          return new Disposable(() => {});
        };
      }
      if (/^on(Did|Will)[A-Z]/.test(prop)) {
        return neverFires;
      }
      throw new Error(`the vscode stand-in has no ${name}.${prop}`);
    },
  });
}

const vscode = {
  version: "1.91.0",
  Disposable,
  EventEmitter,
  Uri,
  Position,
  Range,
  Diagnostic,
  DiagnosticSeverity,
  ViewColumn,
  CancellationError,
  CancellationTokenSource,
  CodeActionKind,
  LogLevel,
  ...subclassed,
  env: namespace("env", { appName: "vscode stand-in", language: "en", machineId: "stand-in", uiKind: 1 }),
  commands: namespace("commands", {
    registerCommand(id, fn) {
      state.commands.set(id, fn);
      return new Disposable(() => state.commands.delete(id));
    },
    executeCommand(id, ...args) {
      return Promise.resolve(state.commands.get(id)?.(...args));
    },
  }),
  window: namespace("window", {
    get activeTextEditor() {
      return state.activeTextEditor;
    },
    get onDidChangeTextEditorSelection() {
      return state.selectionChanged.event;
    },
    createWebviewPanel: webviewPanel,
    get visibleTextEditors() {
      return [];
    },
    tabGroups: { all: [], onDidChangeTabs: neverFires, onDidChangeTabGroups: neverFires },
    createOutputChannel: outputChannel,
    showErrorMessage(message) {
      state.errors.push(message);
      return Promise.resolve(undefined);
    },
    showWarningMessage(message) {
      state.messages.push(message);
      return Promise.resolve(undefined);
    },
    showInformationMessage(message) {
      state.messages.push(message);
      return Promise.resolve(undefined);
    },
  }),
  workspace: namespace("workspace", {
    get workspaceFolders() {
      return state.folders.length ? state.folders : undefined;
    },
    get textDocuments() {
      return state.documents;
    },
    get notebookDocuments() {
      return [];
    },
    getConfiguration: configuration,
    getWorkspaceFolder(uri) {
      return state.folders.find((f) => uri.fsPath.startsWith(f.uri.fsPath + path.sep));
    },
    get onDidOpenTextDocument() {
      return state.opened.event;
    },
    get onDidCloseTextDocument() {
      return state.closed.event;
    },
    get onDidChangeConfiguration() {
      return state.configurationChanged.event;
    },
    createFileSystemWatcher() {
      return { onDidCreate: neverFires, onDidChange: neverFires, onDidDelete: neverFires, dispose() {} };
    },
  }),
  languages: namespace("languages", {
    createDiagnosticCollection: diagnosticCollection,
    match: matches,
  }),
};

function install() {
  const original = Module._resolveFilename;
  Module._resolveFilename = function (request, ...rest) {
    return request === "vscode" ? __filename : original.call(this, request, ...rest);
  };
}

/** The diagnostics of a document, once the client has set some. */
function diagnosticsOf(uri) {
  const key = uri.toString();
  const now = state.diagnostics.get(key);
  if (now !== undefined && now.length > 0) {
    return Promise.resolve(now);
  }
  return new Promise((resolve) => {
    const d = state.diagnosticsChanged.event((changed) => {
      const found = state.diagnostics.get(key);
      if (changed === key && found.length > 0) {
        d.dispose();
        resolve(found);
      }
    });
  });
}

vscode.standIn = { install, reset, state, openDocument, textDocument, textEditor, moveCursor, diagnosticsOf, LogLevel };
module.exports = vscode;
