// The studio's page: draws the frames the server renders, plays them at the
// film's rate, draws the action map and sends its drags back as retimes.
// Frames come as raw RGB bytes, so the canvas holds the renderer's exact
// pixels. Playback is driven by the clock, not by arrivals: the frame shown
// is the one due now, frames ahead are fetched before they are due, and a
// frame that has not come in time is skipped rather than waited for.
"use strict";

const LABEL_WIDTH = 340;   // px: the map's column of statements
const PREFETCH = 48;       // frames fetched ahead of the playhead: two seconds at 24 a second
const IN_FLIGHT = 4;       // frame requests at once
const CACHE_SIZE = 240;    // pictures kept
const REST = 150;          // ms the playhead rests before the frames ahead of it are fetched

const $ = (id) => document.getElementById(id);
const canvas = $("picture");
const ctx = canvas.getContext("2d");

// What tests and benchmarks read: window.studio.
const studio = window.studio = {
  film: null, frame: 1, playing: false, shown: 0, dropped: 0, pxPerFrame: 1, drawnVersion: 0,
  loopIn: null, loopOut: null, selected: null, message: "",
};

// A picture is kept as it came, the box of it that is not background (a
// fifth of the frame or less), and made into the canvas's pixels when it is
// painted: kept as whole ImageData, 240 frames at 640×480 held 295 MB, at
// 1920×1080 2 GB.
const cache = new Map();        // key → picture: {width, height, box, fill, rgb, version}
const pending = new Map();      // key → Promise<picture|null>
let inFlight = 0;
const queue = [];
const running = new Set();      // the jobs whose requests are out

// The newest film the page knows of: from the event that announced it,
// before its description has been read (its picture is asked for at once).
let filmVersion = 0;

function key(n) {
  return `${filmVersion}:${$("shading").value}:${n}`;
}

// An urgent frame (the one to show now: scrubbing, a step, a reload) goes
// ahead of the frames fetched ahead of the playhead, which are dropped while
// they wait (the next prefetch asks again for those still wanted), and it
// does not wait for a free request: behind four prefetches it waited 20–60 ms
// (docs/performance.md, the studio).
function fetchFrame(n, urgent = false) {
  const k = key(n);
  if (cache.has(k)) return Promise.resolve(cache.get(k));
  if (urgent) dropWaiting(k);
  if (pending.has(k)) {
    const waiting = queue.findIndex((job) => job.k === k);
    if (urgent && waiting >= 0) queue.unshift(...queue.splice(waiting, 1).map((job) => ({ ...job, urgent })));
    pump();
    return pending.get(k);
  }
  const version = filmVersion;
  const shading = $("shading").value;
  const p = new Promise((resolve) => {
    const job = { n, k, version, shading, resolve, urgent };
    if (urgent) queue.unshift(job); else queue.push(job);
  });
  pending.set(k, p);
  pump();
  return p;
}

function dropWaiting(except) {
  // An urgent frame that is on its way but no longer wanted (the scrubber
  // has moved on) gives up its request: one urgent request at a time.
  for (const job of running) if (job.urgent && job.k !== except) job.abort();
  for (let i = queue.length - 1; i >= 0; i--) {
    const job = queue[i];
    if (job.k === except) continue;
    queue.splice(i, 1);
    pending.delete(job.k);
    job.resolve(null);
  }
}

function pump() {
  while (queue.length && (inFlight < IN_FLIGHT || queue[0].urgent)) {
    const job = queue.shift();
    if (job.version !== filmVersion) {
      pending.delete(job.k);
      job.resolve(null);
      continue;
    }
    inFlight++;
    running.add(job);
    (socket.ready ? overSocket(job) : overHttp(job)).then((picture) => {
      inFlight--;
      running.delete(job);
      pending.delete(job.k);
      if (picture) {
        picture.version = job.version;
        cache.set(job.k, picture);
        if (cache.size > CACHE_SIZE) cache.delete(cache.keys().next().value);
      }
      job.resolve(picture);
      pump();
    });
  }
}

// Frames come over one WebSocket (mop/studio/framesocket.py): in Chromium a
// fetch of a frame waited 5–9 ms before its first byte, a message on an open
// socket half a millisecond. Over HTTP while the socket is not open.
const socket = { ws: null, ready: false, next: 1, waiting: new Map() };

function connect() {
  const ws = new WebSocket(`ws://${location.host}/api/frames`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { socket.ws = ws; socket.ready = true; };
  ws.onmessage = (e) => arrived(e.data);
  ws.onclose = () => {
    const opened = socket.ws === ws;
    if (opened) { socket.ws = null; socket.ready = false; }
    for (const done of socket.waiting.values()) done(null);
    socket.waiting.clear();
    if (opened) setTimeout(connect, 1000); // the server is still there, or the page has nothing to show anyway
  };
}

function overSocket(job) {
  const id = socket.next++;
  return new Promise((done) => {
    socket.waiting.set(id, done);
    job.abort = () => {
      if (!socket.waiting.delete(id)) return;
      if (socket.ready) socket.ws.send(JSON.stringify({ cancel: [id] }));
      done(null);
    };
    socket.ws.send(JSON.stringify({ id, n: job.n, shading: job.shading || null, urgent: job.urgent }));
  });
}

// A frame: the header's length (4 bytes, little-endian), the header, then the
// box's pixels; or, as text, why there is no picture.
function arrived(data) {
  if (typeof data === "string") {
    const refused = JSON.parse(data);
    const done = socket.waiting.get(refused.id);
    socket.waiting.delete(refused.id);
    if (done) done(null);
    return;
  }
  const length = new DataView(data).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(data, 4, length)));
  const done = socket.waiting.get(header.id);
  if (!done) return; // given up while it was on its way
  socket.waiting.delete(header.id);
  done({ width: header.width, height: header.height, box: header.box, fill: header.fill,
    rgb: new Uint8Array(data, 4 + length) });
}

function overHttp(job) {
  const controller = new AbortController();
  job.abort = () => controller.abort();
  const url = `/api/frame?n=${job.n}&v=${job.version}` + (job.shading ? `&shading=${job.shading}` : "");
  return fetch(url, { signal: controller.signal }).then(async (r) => {
    if (!r.ok) return null;
    const w = Number(r.headers.get("X-Width")), h = Number(r.headers.get("X-Height"));
    const box = r.headers.get("X-Box").split(" ").map(Number);
    const fill = r.headers.get("X-Fill").split(" ").map(Number);
    return { width: w, height: h, box, fill, rgb: new Uint8Array(await r.arrayBuffer()) };
  }).catch(() => null);
}

// RGB bytes as the canvas's RGBA, a pixel a word where the machine is
// little-endian (a word's lowest byte first: red), a byte at a time elsewhere.
const LITTLE_ENDIAN = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

// The server sends the box of the picture that is not background, and the
// background's colour: every pixel outside the box is that colour. The
// canvas is painted from one ImageData, made again only for another size.
let canvasImage = null;

function toImage({ width: w, height: h, box: [left, top, bw, bh], fill: [r, g, b], rgb }) {
  if (!canvasImage || canvasImage.width !== w || canvasImage.height !== h) canvasImage = new ImageData(w, h);
  const image = canvasImage;
  if (LITTLE_ENDIAN) {
    const out = new Uint32Array(image.data.buffer);
    out.fill((0xff000000 | (b << 16) | (g << 8) | r) >>> 0);
    for (let y = 0, i = 0; y < bh; y++) {
      for (let j = (top + y) * w + left, end = j + bw; j < end; i += 3, j++) {
        out[j] = 0xff000000 | (rgb[i + 2] << 16) | (rgb[i + 1] << 8) | rgb[i];
      }
    }
  } else {
    const d = image.data;
    for (let j = 0; j < d.length; j += 4) {
      d[j] = r; d[j + 1] = g; d[j + 2] = b; d[j + 3] = 255;
    }
    for (let y = 0, i = 0; y < bh; y++) {
      for (let j = ((top + y) * w + left) * 4, end = j + bw * 4; j < end; i += 3, j += 4) {
        d[j] = rgb[i]; d[j + 1] = rgb[i + 1]; d[j + 2] = rgb[i + 2]; d[j + 3] = 255;
      }
    }
  }
  return image;
}

// For benchmarks: frame n as the page gets a frame to show now (not painted).
studio.ask = (n) => fetchFrame(n, true).then((picture) => picture !== null);

function paint(n, picture) {
  if (canvas.width !== picture.width || canvas.height !== picture.height) {
    canvas.width = picture.width;
    canvas.height = picture.height;
  }
  ctx.putImageData(toImage(picture), 0, 0);
  studio.shown = n;
  studio.drawnVersion = picture.version;
  canvas.dataset.frame = String(n);
  canvas.dataset.version = String(picture.version);
}

// Show frame n as soon as it is there (scrubbing, stepping, a reload); a
// picture of a film older than the newest is never put over a newer one.
async function show(n) {
  const picture = await fetchFrame(n, true);
  if (picture && n === studio.frame && picture.version === filmVersion) paint(n, picture);
  prefetchSoon(n);
}

// The frames ahead are asked for once the playhead has rested a moment:
// while the scrubber moves, each stop's frames ahead would be unwanted at
// the next, and the server would draw them before the frame wanted next.
let resting = null;

function prefetchSoon(n) {
  clearTimeout(resting);
  resting = setTimeout(() => {
    if (!studio.playing && studio.film && studio.frame === n) prefetch(n);
  }, REST);
}

// A new film: the older film's frames are not wanted now, and the picture
// at the playhead is asked for at once.
function newFilm(version) {
  if (version <= filmVersion) return false;
  filmVersion = version;
  queue.length = 0;
  for (const job of running) if (job.version !== version) job.abort();
  if (studio.film) show(studio.frame);
  return true;
}

// The frames after the playhead, fetched while the page is idle, so that
// play starts with a second of film in hand instead of waiting for it.
function prefetch(n) {
  const film = studio.film;
  const [a, b] = loopRange();
  for (let i = 1; i <= PREFETCH; i++) {
    let m = n + i;
    if ($("loop").checked && m > b) m = a + ((m - a) % (b - a + 1));
    if (m <= film.frames) fetchFrame(m);
  }
}

function setFrame(n, draw = true) {
  const film = studio.film;
  if (!film || film.frames < 1) return;
  n = Math.max(1, Math.min(film.frames, Math.round(n)));
  studio.frame = n;
  $("scrub").value = String(n);
  $("counter").textContent = `frame ${n} / ${film.frames}`;
  placePlayhead();
  if (draw) show(n);
}

// ---------------------------------------------------------------- playback

let clock = null; // {t0, f0}

function loopRange() {
  const film = studio.film;
  if ($("loop").checked && studio.loopIn !== null && studio.loopOut !== null && studio.loopIn <= studio.loopOut) {
    return [studio.loopIn, studio.loopOut];
  }
  return [1, film.frames];
}

function due(now) {
  const [a, b] = loopRange();
  // An animation frame's time is when its frame began, which can be a
  // moment before play was pressed: never a step back.
  const step = Math.max(0, Math.floor(((now - clock.t0) / 1000) * studio.film.fps));
  let n = clock.f0 + step;
  if ($("loop").checked && clock.f0 >= a && clock.f0 <= b) {
    n = a + ((n - a) % (b - a + 1));
  }
  return n;
}

// The clock starts once the frame after the playhead is in hand, or after
// START_WAIT: play pressed as the studio opens (the server still making the
// map) found the first frames ahead not yet come, and skipped one.
const START_WAIT = 100; // ms

async function play() {
  if (!studio.film || studio.film.frames < 1) return;
  const [a, b] = loopRange();
  if (studio.frame >= b || studio.frame < a) setFrame(a, false);
  studio.playing = true;
  studio.dropped = 0;
  $("play").textContent = "❚❚";
  const pressed = clock = { t0: null, f0: studio.frame };
  prefetch(studio.frame);
  const next = fetchFrame(studio.frame < studio.film.frames ? studio.frame + 1 : studio.frame);
  await Promise.race([next, new Promise((r) => setTimeout(r, START_WAIT))]);
  if (clock !== pressed) return; // paused, or pressed again, meanwhile
  clock.t0 = performance.now();
  requestAnimationFrame(tick);
}

function pause() {
  studio.playing = false;
  clock = null;
  $("play").textContent = "▶";
  show(studio.frame);
}

function tick(now) {
  if (!studio.playing || clock === null || clock.t0 === null) return;
  let n = due(now);
  const film = studio.film;
  if (!$("loop").checked && n > film.frames) {
    setFrame(film.frames, false);
    pause();
    return;
  }
  if (n !== studio.frame) {
    const k = key(n);
    if (cache.has(k)) {
      paint(n, cache.get(k));
    } else {
      studio.dropped++; // not here in time: skipped, the clock goes on
    }
    setFrame(n, false);
    $("dropped").textContent = studio.dropped ? `${studio.dropped} frames skipped` : "";
  }
  prefetch(n);
  requestAnimationFrame(tick);
}

// ---------------------------------------------------------------- the action map

function trackWidth() {
  return Math.max(300, Math.min(1200, document.body.clientWidth - LABEL_WIDTH - 40));
}

function xOf(frame) {
  return (frame - 1) * studio.pxPerFrame;
}

function placePlayhead() {
  if (!studio.film) return;
  $("playhead").style.left = `${LABEL_WIDTH + xOf(studio.frame) + studio.pxPerFrame / 2}px`;
}

const folded = new Map(); // a row's place (file:line:col) → open?

function placeOf(row) {
  return `${row.line}:${row.col}:${row.label}`;
}

function drawTicks(width) {
  const frames = studio.film.frames;
  const ticks = $("ticks");
  ticks.innerHTML = "";
  ticks.style.width = `${width}px`;
  // A tick's label needs about 7 px a digit and a gap: never more ticks than fit.
  const room = 7 * String(frames).length + 24;
  const most = Math.max(1, Math.floor(width / room));
  const raw = Math.max(1, frames / most);
  const power = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * power).find((s) => s >= raw);
  const at = [1];
  for (let f = step; f <= frames; f += step) if (xOf(f) - xOf(at[at.length - 1]) >= room) at.push(f);
  for (const f of at) {
    const t = document.createElement("span");
    t.className = "tick";
    t.style.left = `${xOf(f)}px`;
    t.textContent = String(f);
    ticks.appendChild(t);
  }
}

function drawMap() {
  const film = studio.film;
  const rows = $("rows");
  rows.innerHTML = "";
  document.documentElement.style.setProperty("--label", `${LABEL_WIDTH}px`);
  if (!film || film.frames < 1) return;
  const width = trackWidth();
  studio.pxPerFrame = width / film.frames;
  drawTicks(width);
  const add = (row, depth, part) => {
    const div = document.createElement("div");
    div.className = "row";
    div.dataset.row = String(row.id);
    const label = document.createElement("div");
    label.className = "label";
    label.style.paddingLeft = `${4 + depth * 14}px`;
    const open = folded.get(placeOf(row)) === true;
    const fold = document.createElement("span");
    fold.className = "fold";
    fold.textContent = row.children.length ? (open ? "▾" : "▸") : "";
    fold.addEventListener("click", () => { folded.set(placeOf(row), !open); drawMap(); });
    label.appendChild(fold);
    label.appendChild(document.createTextNode(row.label));
    label.title = `${row.label}\n${row.file}:${row.line}`;
    div.appendChild(label);
    const track = document.createElement("div");
    track.className = "track";
    track.style.width = `${width}px`;
    if (row.first !== null) {
      const bar = document.createElement("div");
      bar.className = "bar" + (row.fixed ? " fixed" : "") + (part ? " part" : "");
      bar.dataset.row = String(row.id);
      bar.dataset.first = String(row.first);
      bar.dataset.last = String(row.last);
      bar.style.left = `${xOf(row.first)}px`;
      bar.style.width = `${Math.max(2, xOf(row.last + 1) - xOf(row.first))}px`;
      if (row.bars.length > 1) {
        // Several stretches (a routine going round, a call with gaps): each
        // drawn inside the span that a drag moves.
        bar.classList.add("multi");
        for (const b of row.bars) {
          const piece = document.createElement("div");
          piece.className = "piece";
          piece.style.left = `${xOf(b.first) - xOf(row.first)}px`;
          piece.style.width = `${Math.max(1, xOf(b.last + 1) - xOf(b.first))}px`;
          bar.appendChild(piece);
        }
      }
      if (!row.fixed) {
        for (const side of ["left", "right"]) {
          const h = document.createElement("div");
          h.className = `handle ${side}`;
          h.dataset.side = side;
          bar.appendChild(h);
        }
      }
      bar.addEventListener("mousedown", (e) => startDrag(e, row, bar));
      bar.addEventListener("mousemove", (e) => tip(e, row));
      bar.addEventListener("mouseleave", () => { $("tip").hidden = true; });
      if (studio.selected === row.id) bar.classList.add("selected");
      track.appendChild(bar);
    } else {
      const dot = document.createElement("div");
      dot.className = "setup";
      dot.title = `${row.label}: set-up, before frame 1`;
      track.appendChild(dot);
    }
    div.appendChild(track);
    if (studio.selected === row.id) div.classList.add("selected");
    rows.appendChild(div);
    if (open) for (const c of row.children) add(c, depth + 1, true);
  };
  for (const row of film.rows) add(row, 0, false);
  document.querySelectorAll("#map .conflict").forEach((el) => el.remove());
  for (const c of film.conflicts) {
    const band = document.createElement("div");
    band.className = "conflict";
    band.style.left = `${LABEL_WIDTH + xOf(c.first)}px`;
    band.style.width = `${Math.max(2, xOf(c.last + 1) - xOf(c.first))}px`;
    band.title = c.summary;
    $("map").appendChild(band);
  }
  placePlayhead();
}

function tip(e, row) {
  const t = $("tip");
  const frames = row.first === null ? "set-up" : `frames ${row.first}–${row.last} (${row.last - row.first + 1})`;
  const times = row.bars.length > 1 ? `, ${row.bars.length} times` : "";
  t.textContent = `${row.label}\n${frames}${times}\n${row.file}:${row.line}: ${row.source}` +
    (row.fixed ? `\n${row.fixed}` : "");
  t.style.left = `${e.clientX + 12}px`;
  t.style.top = `${e.clientY + 12}px`;
  t.hidden = false;
}

function findRow(id, rows = studio.film.rows) {
  for (const r of rows) {
    if (r.id === id) return r;
    const inner = findRow(id, r.children);
    if (inner) return inner;
  }
  return null;
}

function select(row) {
  studio.selected = row.id;
  $("statement").textContent = `${row.file}:${row.line}: ${row.source}` +
    (row.first !== null ? `   (frames ${row.first}–${row.last})` : "   (set-up)");
  document.querySelectorAll(".selected").forEach((el) => el.classList.remove("selected"));
  document.querySelectorAll(`[data-row="${row.id}"]`).forEach((el) => el.classList.add("selected"));
}

function say(text) {
  studio.message = text;
  $("status").textContent = text;
}

// A press on a bar: a click jumps to its first frame; a drag retimes it.
function startDrag(e, row, bar) {
  e.preventDefault();
  const side = e.target.dataset.side || "whole";
  const x0 = e.clientX;
  const left0 = parseFloat(bar.style.left), width0 = parseFloat(bar.style.width);
  let moved = 0;
  const period = row.period;
  const move = (ev) => {
    const df = Math.round((ev.clientX - x0) / studio.pxPerFrame);
    moved = Math.max(moved, Math.abs(ev.clientX - x0));
    if (!period || moved < 3) return;
    const [s, t] = proposed(period, side, df);
    bar.style.left = `${xOf(s)}px`;
    bar.style.width = `${Math.max(2, xOf(t + 1) - xOf(s))}px`;
    say(`${row.label}: ${s}, ${t}`);
  };
  const up = async (ev) => {
    window.removeEventListener("mousemove", move);
    window.removeEventListener("mouseup", up);
    const df = Math.round((ev.clientX - x0) / studio.pxPerFrame);
    if (moved < 3 || df === 0) {
      bar.style.left = `${left0}px`;
      bar.style.width = `${width0}px`;
      select(row);
      if (row.first !== null) setFrame(row.first);
      if (moved >= 3 && !period) say(`cannot drag this bar: ${row.fixed}`);
      return;
    }
    if (!period) {
      bar.style.left = `${left0}px`;
      bar.style.width = `${width0}px`;
      say(`cannot drag this bar: ${row.fixed}`);
      return;
    }
    const [s, t] = proposed(period, side, df);
    await send("/api/retime", { row: row.id, start: s, end: t, digest: studio.film.digest });
  };
  window.addEventListener("mousemove", move);
  window.addEventListener("mouseup", up);
}

function proposed([s, t], side, df) {
  if (side === "left") return [Math.max(1, Math.min(t, s + df)), t];
  if (side === "right") return [s, Math.max(s, t + df)];
  const d = Math.max(1 - s, df);
  return [s + d, t + d];
}

async function send(url, body) {
  const r = await fetch(url, { method: "POST", headers: { "Content-Type": "application/json" },
    body: JSON.stringify(body) });
  const answer = await r.json();
  if (r.status === 409) {
    say(`${answer.error}: the page has read it again`);
  } else if (!r.ok) {
    say(answer.error);
  } else {
    say(url.endsWith("undo") ? "undone" : "retimed");
  }
  await loadFilm();
}

// ---------------------------------------------------------------- the film and its reloads

// One read of the film at a time, the last one asked for after it: two
// saves in quick succession (an editor that writes a file in two steps)
// must not leave the page with the older answer.
let loading = null;
let again = false;
let drawnMap = "";

async function loadFilm() {
  if (loading) {
    again = true;
    return loading;
  }
  loading = (async () => {
    do {
      again = false;
      await readFilm();
    } while (again);
  })();
  try {
    await loading;
  } finally {
    loading = null;
  }
}

async function readFilm() {
  const r = await fetch("/api/film");
  const film = await r.json();
  const before = studio.film;
  if (before && film.version < before.version) return;
  studio.film = film;
  $("name").textContent = `MOP studio — ${film.name}`;
  const errors = $("errors");
  const problems = film.diagnostics.length > 0;
  errors.hidden = !problems;
  errors.textContent = problems ? film.report : "";
  errors.className = film.ok ? "warnings" : "";
  $("undo").disabled = !film.can_undo;
  $("checking").textContent = film.checking ? "looking for objects passing into each other…" : "";
  if (film.frames < 1) return;
  $("scrub").max = String(film.frames);
  studio.frame = Math.max(1, Math.min(film.frames, studio.frame));
  // The picture is asked for before the map is drawn, so that the two overlap.
  const fresh = newFilm(film.film_version) || !before || before.film_version !== film.film_version;
  // The new picture is painted before the map is compared and drawn, which
  // would hold the page's thread while the picture waits.
  const picture = pending.get(key(studio.frame));
  if (fresh && picture) await picture;
  // Redrawn only when it changed: a redraw under the pointer would end a drag.
  const map = JSON.stringify([film.rows, film.conflicts]);
  if (map !== drawnMap) {
    drawnMap = map;
    drawMap();
  }
  setFrame(studio.frame, fresh);
}

function listen() {
  const events = new EventSource("/api/events");
  events.addEventListener("film", (e) => {
    const [version, film] = e.data.split(" ").map(Number);
    // A new film's picture is asked for at once, and its description read
    // once the picture is in: both at once, the description's 100 KB and
    // more held up the picture.
    const picture = newFilm(film) ? pending.get(key(studio.frame)) : null;
    if (!studio.film || version !== studio.film.version) {
      if (picture) picture.then(() => loadFilm()); else loadFilm();
    }
  });
}

// ---------------------------------------------------------------- controls

$("play").addEventListener("click", () => (studio.playing ? pause() : play()));
$("scrub").addEventListener("input", (e) => { if (studio.playing) pause(); setFrame(Number(e.target.value)); });
$("shading").addEventListener("change", () => setFrame(studio.frame));
$("mark-in").addEventListener("click", () => markIn());
$("mark-out").addEventListener("click", () => markOut());
$("loop").addEventListener("change", () => showLoop());
$("undo").addEventListener("click", () => undo());

function markIn() { studio.loopIn = studio.frame; if (studio.loopOut !== null && studio.loopOut < studio.loopIn) studio.loopOut = null; showLoop(); }
function markOut() { studio.loopOut = studio.frame; if (studio.loopIn !== null && studio.loopIn > studio.loopOut) studio.loopIn = null; showLoop(); }
function showLoop() {
  $("loop-range").textContent = `${studio.loopIn ?? "…"}–${studio.loopOut ?? "…"}`;
  if (studio.playing && clock) { clock.f0 = studio.frame; if (clock.t0 !== null) clock.t0 = performance.now(); }
}
function undo() { return send("/api/undo", { digest: studio.film.digest }); }

document.addEventListener("keydown", (e) => {
  if (!studio.film || e.target.tagName === "SELECT") return;
  const [a, b] = loopRange();
  const keys = {
    ArrowLeft: () => { pause(); setFrame(studio.frame - 1); },
    ArrowRight: () => { pause(); setFrame(studio.frame + 1); },
    Home: () => { pause(); setFrame($("loop").checked ? a : 1); },
    End: () => { pause(); setFrame($("loop").checked ? b : studio.film.frames); },
    " ": () => (studio.playing ? pause() : play()),
    "[": markIn,
    "]": markOut,
  };
  if ((e.ctrlKey || e.metaKey) && e.key === "z") {
    e.preventDefault();
    if (studio.film.can_undo) undo();
    return;
  }
  if (keys[e.key]) {
    e.preventDefault();
    keys[e.key]();
  }
});

// From an editor beside the page (the VS Code panel): the cursor is on a
// line, so the bar of the statement there is shown and the playhead goes to it.
window.addEventListener("message", (e) => {
  const m = e.data;
  if (!m || m.type !== "cursor" || !studio.film) return;
  const row = rowAtLine(Number(m.line), studio.film.rows);
  if (!row) return;
  select(row);
  if (row.first !== null) setFrame(row.first);
});

function rowAtLine(line, rows) {
  for (const r of rows) {
    if (line >= r.line && line <= r.end_line) return r;
  }
  return null;
}

window.addEventListener("resize", () => { if (studio.film) drawMap(); });

connect();
loadFilm().then(listen);
