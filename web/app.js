// The sandbox page: drives the JSON API, embeds the session's viser viewer, and while the user
// controls a player captures keys and mouse (capture phase, on the page and inside the viewer,
// so viser's camera keys do not fire) and streams the held state at 60 Hz.
// Everything the page shows (panel, HUD over the view, kill feed, legend) is drawn from one
// session state per refresh; the viewer itself only draws the scene.
"use strict";

const KEYMAP = { KeyW: "w", KeyA: "a", KeyS: "s", KeyD: "d", ShiftLeft: "shift", ShiftRight: "shift",
  ControlLeft: "ctrl", ControlRight: "ctrl", Space: "space", KeyE: "e", KeyR: "r" };
const SENSITIVITY = 0.15; // degrees per pixel of mouse movement
const SLOTS = ["CT0", "CT1", "CT2", "CT3", "CT4", "T0", "T1", "T2", "T3", "T4"];
const REFRESH_MS = 500;
const $ = (id) => document.getElementById(id);

let sessionId = new URLSearchParams(location.hash.slice(1)).get("session") || localStorage.getItem("session");
let state = null;
let sources = []; // movement sources a player can be given (GET /api/sources; "human" is Take control)
let legend = null; // colours of the view (GET /api/legend)
let clipsOfRound = null; // the round the clip list was read in
let shownError = null; // the game loop's error last reported (each is said once)
const control = { name: null, worker: null, keys: new Set(), fire: false }; // the held state; a worker streams it

// --- messages: they stay until dismissed or replaced by the next one of the same kind ------
function say(text, kind = "info") {
  const box = $("messages");
  box.querySelector(`.${kind}`)?.remove();
  const div = document.createElement("div");
  div.className = `message ${kind}`;
  div.innerHTML = `<span></span><button class="dismiss" title="dismiss">✕</button>`;
  div.firstChild.textContent = text;
  div.querySelector(".dismiss").onclick = () => div.remove();
  box.prepend(div);
  return div;
}

class ApiError extends Error {
  constructor(status, detail) { super(detail); this.status = status; }
}

async function request(method, path, body) {
  const response = await fetch(path, {
    method, headers: { "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (response.status === 204) return null;
  const text = await response.text();
  let data = null;
  try { data = JSON.parse(text); } catch (e) { data = { detail: text.slice(0, 300) || response.statusText }; }
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail
      : (data.detail || []).map((d) => `${(d.loc || []).slice(1).join(".")}: ${d.msg}`).join("; ");
    throw new ApiError(response.status, detail || `HTTP ${response.status}`);
  }
  return data;
}

// An action: its errors are shown (and stay), its success is confirmed when `done` says how.
async function act(what, method, path, body, done) {
  try {
    const data = await request(method, path, body);
    if (done) say(typeof done === "function" ? done(data) : done, "info");
    if (data && data.id === sessionId && data.players) show(data);
    return data;
  } catch (e) {
    say(`${what} failed: ${e.message}`, "error");
    throw e;
  }
}

function sourceOptions(value) {
  return sources.map((s) => `<option${s === value ? " selected" : ""}>${s}</option>`).join("");
}

// --- the session ----------------------------------------------------------------------------
async function newSession() {
  const start = $("start").value;
  const body = { default_source: $("default-source").value, seed: Math.floor(Math.random() * 1e6) };
  if (start === "random") {
    body.random = { offense: +$("offense").value, defense: +$("defense").value, bombsite: $("site").value || null };
  } else if (start === "current" && sessionId) {
    body.from_session = sessionId;
  } else {
    body.scenario = start;
  }
  const previous = sessionId;
  if (previous && start !== "current") await deleteSession(previous); // room for the new one
  const created = await act("New session", "POST", "/api/sessions", body);
  if (previous && start === "current") await deleteSession(previous);
  openSession(created.id);
  say(`new session: ${start === "random" ? "random retake" : start}`);
}

async function deleteSession(id) {
  try { await request("DELETE", `/api/sessions/${id}`); } catch (e) { /* already gone */ }
}

function openSession(id) {
  releaseControl();
  sessionId = id;
  state = null;
  clipsOfRound = null;
  localStorage.setItem("session", id);
  location.hash = `session=${id}`;
  $("session-id").textContent = `id ${id}`;
  $("loading").hidden = false;
  $("viewer").src = `/viewer/${id}/`;
  $("download-setup").href = `/api/sessions/${id}/scenario?what=setup`;
  $("download-current").href = `/api/sessions/${id}/scenario?what=current`;
  $("clips").innerHTML = "";
  watchLoading();
}

// One refresh at a time; a reply for a session the page has since left is dropped.
async function refresh() {
  const id = sessionId;
  if (!id) return;
  try {
    const fresh = await request("GET", `/api/sessions/${id}`);
    if (id === sessionId) show(fresh);
  } catch (e) {
    if (id === sessionId && e.status === 404) {
      sessionId = null;
      localStorage.removeItem("session");
      say("the session has ended (the service restarted or it was deleted); start a new one", "error");
    }
  }
}

function show(fresh) {
  state = fresh;
  drawPreview();
  const clock = `${state.seconds_to_explosion.toFixed(1)} s to explosion · site ${state.bombsite} · tick ${state.tick}`;
  $("hud-clock").textContent = clock + (state.paused ? " · paused" : "") + (state.recording ? " · ● recording" : "");
  $("hud-result").textContent = state.result
    ? ` · ${state.result.winner} won (${state.result.reason.replaceAll("_", " ")})` : "";
  $("pause").textContent = state.editing ? "Start" : state.paused ? "Play" : "Pause";
  $("edit").textContent = state.editing ? "Start" : "Edit setup";
  $("edit-status").textContent = state.editing
    ? "editing the setup: drag players, set yaw and health below; Start plays it"
    : "edits change the setup; the round starts again from it";
  document.body.classList.toggle("editing", state.editing);
  if (document.activeElement !== $("time-left")) $("time-left").value = state.setup_time_left;
  $("record").textContent = state.recording ? "Stop recording" : "Record clip";
  $("bombsite").value = state.bombsite;
  if (document.activeElement !== $("speed")) $("speed").value = String(state.speed);
  $("overlay-team").value = state.view.overlay_team;
  $("place-labels").checked = state.view.place_labels;
  $("follow").checked = state.view.follow;
  if (state.error && state.error !== shownError) say(`the game loop stopped: ${state.error}`, "error");
  shownError = state.error;
  drawPlayers();
  drawLegend();
  drawKills();
  drawTimeline();
  if (clipsOfRound !== state.round) { clipsOfRound = state.round; listClips(); }
}

function drawPlayers() {
  const selected = state.view.selected;
  const rows = state.players.map((p) => {
    const human = p.source === "human";
    const mine = control.name === p.name;
    const controller = human ? (mine ? "you" : "human")
      : `<select data-player="${p.name}" class="source">${sourceOptions(p.source)}</select>`;
    return `<tr data-select="${p.name}" class="${p.team} ${p.alive ? "" : "dead"} ${mine ? "controlling" : ""} ${p.name === selected ? "selected" : ""}">
      <td>${p.name}</td><td>${Math.round(p.health)} / ${Math.round(p.armor)}${p.helmet ? "+h" : ""}</td>
      <td>${state.editing ? setupInputs(p) : `${p.weapon} · ${p.ammo}${p.defuse_kit ? " · kit" : ""}<div class="small">${p.place || "–"}${p.intent ? " · " + p.intent : ""}</div>`}</td>
      <td>${controller}</td>
      <td><button data-take="${p.name}" ${p.alive ? "" : "disabled"}>${mine ? "Hand back" : "Take control"}</button></td>
      <td><button data-remove="${p.name}" title="remove">✕</button></td></tr>`;
  });
  const body = $("players").querySelector("tbody");
  if (document.activeElement && body.contains(document.activeElement) && ["SELECT", "INPUT"].includes(document.activeElement.tagName)) return; // mid-choice
  body.innerHTML = rows.join("");
}

function setupInputs(p) {
  return `yaw <input type="number" class="num" data-yaw="${p.name}" min="-180" max="180" step="5" value="${Math.round(((p.yaw + 540) % 360) - 180)}">
    hp <input type="number" class="num" data-health="${p.name}" min="1" max="100" value="${Math.round(p.health)}">`;
}

function drawLegend() {
  if (!legend) return;
  const team = state.view.overlay_team;
  const swatch = (rgb, shape = "line") => `<span class="swatch ${shape}" style="--c: rgb(${rgb.join(",")})"></span>`;
  const enemies = team === "none" ? [] : state.players.filter((p) => p.team !== team);
  const hidden = new Set(state.view.hidden_enemies);
  const key = JSON.stringify([team, enemies.map((p) => p.name), [...hidden]]);
  if ($("legend").dataset.key === key) return;
  $("legend").dataset.key = key;
  const rows = [
    `${swatch(legend.teams.CT, "figure")} CT ${swatch(legend.teams.T, "figure")} T ${swatch(legend.dead, "figure")} dead; the nose points where a player faces`,
    `${swatch(legend.bomb, "figure")} bomb · ${swatch(legend.kill, "cross")} where a player fell (this round)`,
    ...(team === "none" ? [] : [
      `${swatch(legend.selected, "box")} the selected player's danger area · ${swatch(legend.aim)} its aim · ${swatch(legend.arrows, "arrow")} its likeliest moves (model players)`,
      `probability lines: where ${team} thinks each enemy may be, dimmer the longer unseen:`,
      ...enemies.map((p) => `<label class="enemy">${swatch(legend.enemies[SLOTS.indexOf(p.name) % 5])}
        <input type="checkbox" data-enemy="${p.name}" ${hidden.has(p.name) ? "" : "checked"}> ${p.name}</label>`),
    ]),
  ];
  $("legend").innerHTML = rows.map((r) => `<div>${r}</div>`).join("");
}

function drawKills() {
  const feed = state.kills.slice(-5).map((k) => `<div>${k.killer} ✕ ${k.victim} <span class="small">${(k.tick / 128).toFixed(1)} s</span></div>`);
  $("killfeed").innerHTML = feed.join("");
}

// The round's timeline: from its first moment to the latest tick, kills marked.
function drawTimeline() {
  const { first, last } = state.timeline;
  const scrub = $("scrub");
  scrub.min = first; scrub.max = Math.max(last, first + 1);
  if (document.activeElement !== scrub) scrub.value = state.tick;
  const span = Math.max(last - first, 1);
  $("kill-ticks").innerHTML = state.kills.map((k) =>
    `<span title="${k.killer} ✕ ${k.victim}" style="left: ${(100 * (k.tick - first)) / span}%"></span>`).join("");
  $("scrub-at").textContent = `${(state.tick / 128).toFixed(1)} s of ${(last / 128).toFixed(1)} s`;
}

$("scrub").onchange = async () => {
  const tick = +$("scrub").value;
  const reseed = !$("replay").checked;
  await act("Rewind", "POST", `${base()}/rewind`, { tick, reseed },
    (s) => `back at ${(s.tick / 128).toFixed(1)} s, paused: Play goes on from here${reseed ? " (new dice: a branch)" : " (as it went)"}`);
  $("scrub").blur();
};

async function setView(change) {
  await act("View", "PUT", `/api/sessions/${sessionId}/view`, change);
}

$("players").addEventListener("change", async (event) => {
  const { yaw, health } = event.target.dataset;
  if (yaw) return act(`Yaw of ${yaw}`, "PUT", `/api/sessions/${sessionId}/players/${yaw}`, { yaw: +event.target.value }, `${yaw} faces ${event.target.value}°`);
  if (health) return act(`Health of ${health}`, "PUT", `/api/sessions/${sessionId}/players/${health}`, { health: Math.round(+event.target.value) }, `${health} has ${event.target.value} hp`);
  const name = event.target.dataset.player;
  if (name) await act(`Controller of ${name}`, "PUT", `/api/sessions/${sessionId}/players/${name}/source`, { source: event.target.value }, `${name} now moves by ${event.target.value}`);
  event.target.blur();
});

$("players").addEventListener("click", async (event) => {
  const take = event.target.dataset.take, remove = event.target.dataset.remove;
  if (take) return control.name === take ? releaseControl() : takeControl(take);
  if (remove) return act(`Removing ${remove}`, "DELETE", `/api/sessions/${sessionId}/players/${remove}`, undefined, `${remove} removed`);
  const row = event.target.closest("tr[data-select]");
  if (row && event.target.tagName !== "SELECT") setView({ selected: row.dataset.select });
});

$("legend").addEventListener("change", (event) => {
  const boxes = [...$("legend").querySelectorAll("[data-enemy]")];
  setView({ hidden_enemies: boxes.filter((b) => !b.checked).map((b) => b.dataset.enemy) });
});
$("overlay-team").onchange = () => setView({ overlay_team: $("overlay-team").value });
$("place-labels").onchange = () => setView({ place_labels: $("place-labels").checked });
$("follow").onchange = () => setView({ follow: $("follow").checked });

// --- the viewer's start-up ------------------------------------------------------------------
// The viewer is up once its client says it is connected (the server sends the whole scene on
// connect, and the client draws it within a frame or two).
function watchLoading() {
  const id = sessionId;
  const timer = setInterval(() => {
    const doc = viewerDocument();
    const ready = doc && doc.body && doc.querySelector("canvas") && doc.body.innerText.includes("Connected");
    if (ready || id !== sessionId) { $("loading").hidden = !!ready || $("loading").hidden; clearInterval(timer); }
  }, 200);
}

// --- the map in 2-D until the 3-D view has drawn ----------------------------------------------
// The radar and the players' dots, framed as the 3-D view's first frame, so the map is on
// screen within a second or two however long the viewer's client takes to start.
let preview = null; // GET /api/map, with its picture once loaded

async function loadPreview() {
  const map = await request("GET", "/api/map");
  const picture = new Image();
  picture.onload = () => { preview = { ...map, picture }; drawPreview(); };
  picture.src = map.image;
}

function drawPreview() {
  const canvas = $("preview");
  if (!preview || $("loading").hidden) return;
  const w = canvas.clientWidth, h = canvas.clientHeight;
  [canvas.width, canvas.height] = [w, h];
  const ctx = canvas.getContext("2d");
  const scale = h / preview.view.height; // pixels per world unit
  const [cx, cy] = preview.view.centre;
  const px = (x) => w / 2 + (x - cx) * scale, py = (y) => h / 2 - (y - cy) * scale;
  const [x0, y0, x1, y1] = preview.bounds;
  ctx.drawImage(preview.picture, px(x0), py(y1), (x1 - x0) * scale, (y1 - y0) * scale);
  ctx.font = "12px sans-serif";
  ctx.textAlign = "center";
  for (const p of (state && state.id === sessionId && legend ? state.players : [])) {
    const [x, y] = [px(p.position[0]), py(p.position[1])];
    ctx.fillStyle = `rgb(${(p.alive ? legend.teams[p.team] : legend.dead).join(",")})`;
    ctx.beginPath();
    ctx.arc(x, y, Math.max(55 * scale, 4), 0, 2 * Math.PI);
    ctx.fill();
    ctx.fillStyle = "#fff";
    ctx.fillText(p.name, x, y - Math.max(55 * scale, 4) - 4);
  }
}

// --- playing as a player --------------------------------------------------------------------
function takeControl(name) {
  releaseControl();
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const worker = new Worker("/web/control-worker.js");
  Object.assign(control, { name, worker, keys: new Set(), fire: false });
  worker.onmessage = (event) => {
    if (event.data.type === "closed" && control.worker === worker) { releaseControl(); say(`control of ${name} ended`); }
    else if (event.data.type === "reply" && event.data.data.error) say(event.data.data.error, "error");
  };
  worker.postMessage({ type: "open", url: `${scheme}://${location.host}/api/sessions/${sessionId}/control/${name}` });
  $("control-status").textContent = `controlling ${name}: W A S D, shift walk, ctrl crouch, space jump, E defuse, R reload; click the view to aim and fire, Esc to hand back`;
  setView({ selected: name });
}

function releaseControl() {
  if (!control.worker) return;
  control.worker.postMessage({ type: "close" });
  control.worker.terminate();
  Object.assign(control, { name: null, worker: null });
  $("control-status").textContent = "";
  const doc = viewerDocument();
  if (doc && doc.pointerLockElement) doc.exitPointerLock();
}

function sendState() {
  if (control.worker) control.worker.postMessage({ type: "state", keys: [...control.keys], fire: control.fire });
}

function onKey(event) {
  if (!control.name) return onShortcut(event);
  const key = KEYMAP[event.code];
  if (!key) { if (event.code === "Escape") releaseControl(); return; }
  event.preventDefault();
  event.stopImmediatePropagation();
  const held = control.keys.has(key);
  if (event.type === "keydown") control.keys.add(key); else control.keys.delete(key);
  if (held !== control.keys.has(key)) sendState();
}

// --- shortcuts (while not playing) ----------------------------------------------------------
function onShortcut(event) {
  if (event.type !== "keydown" || !state || event.ctrlKey || event.metaKey || event.altKey) return;
  const tag = (event.target.tagName || "").toUpperCase();
  if (["INPUT", "SELECT", "TEXTAREA"].includes(tag)) return;
  const names = state.players.map((p) => p.name);
  const digit = "1234567890".indexOf(event.key);
  const actions = {
    " ": () => $("pause").click(),
    ".": () => $("step").click(),
    r: () => $("reset").click(),
    c: () => takeControl(state.view.selected),
    f: () => setView({ follow: !state.view.follow }),
    "?": () => toggleHelp(),
    Escape: () => toggleHelp(false),
    Tab: () => setView({ selected: names[(names.indexOf(state.view.selected) + 1) % names.length] }),
  };
  let run = actions[event.key];
  if (digit >= 0 && names.includes(SLOTS[digit])) run = () => setView({ selected: SLOTS[digit] });
  if (!run) return;
  event.preventDefault();
  event.stopImmediatePropagation();
  run();
}

function toggleHelp(open = $("help").hidden) { $("help").hidden = !open; }
$("help-button").onclick = () => toggleHelp();
$("help-close").onclick = () => toggleHelp(false);

function onMouse(event) {
  if (!control.name) return;
  event.stopImmediatePropagation();
  event.preventDefault();
  if (event.type === "mousemove") {
    control.worker.postMessage({ type: "turn", dyaw: -event.movementX * SENSITIVITY, dpitch: event.movementY * SENSITIVITY });
  } else if (event.button === 0) {
    control.fire = event.type === "mousedown";
    sendState();
    const doc = viewerDocument();
    if (event.type === "mousedown" && doc && !doc.pointerLockElement) doc.body.requestPointerLock();
  }
}

function capture(target) {
  for (const type of ["keydown", "keyup"]) target.addEventListener(type, onKey, true);
  for (const type of ["mousedown", "mouseup", "mousemove", "pointerdown", "pointerup", "pointermove"]) {
    target.addEventListener(type, (e) => (e.type.startsWith("mouse") ? onMouse(e) : control.name && e.stopImmediatePropagation()), true);
  }
  target.addEventListener("wheel", onWheel, { capture: true, passive: false });
}

// The wheel zooms about the pointer (viser's own zooms about the view's centre): turns are
// summed and sent at most every 60 ms; the service moves the viewer's camera.
let zoomPending = null;
function onWheel(event) {
  event.preventDefault();
  event.stopImmediatePropagation();
  if (control.name || !sessionId) return;
  const view = $("viewer").contentWindow;
  const at = { x: (event.clientX / view.innerWidth) * 2 - 1, y: 1 - (event.clientY / view.innerHeight) * 2 };
  const factor = Math.exp(event.deltaY * 0.002);
  if (zoomPending) { Object.assign(zoomPending, at); zoomPending.factor *= factor; return; }
  zoomPending = { ...at, factor };
  setTimeout(async () => {
    const zoom = zoomPending;
    zoomPending = null;
    zoom.factor = Math.min(5, Math.max(0.2, zoom.factor));
    try { await request("POST", `${base()}/zoom`, zoom); } catch (e) { say(`Zoom failed: ${e.message}`, "error"); }
  }, 60);
}

function viewerDocument() {
  try { return $("viewer").contentDocument; } catch (e) { return null; }
}

window.addEventListener("keydown", onKey, true);
window.addEventListener("keyup", onKey, true);
$("viewer").addEventListener("load", () => { const w = $("viewer").contentWindow; if (w) capture(w); });

// --- buttons ----------------------------------------------------------------------------------
$("new-session").onclick = newSession;
$("delete-session").onclick = async () => {
  if (!sessionId) return;
  releaseControl();
  await act("Delete", "DELETE", `/api/sessions/${sessionId}`, undefined, "session deleted");
  sessionId = null; state = null; localStorage.removeItem("session"); $("viewer").src = "about:blank";
};
const base = () => `/api/sessions/${sessionId}`;
$("pause").onclick = () => act("Pause", "PUT", `${base()}/clock`, { paused: !state.paused });
$("edit").onclick = () => act("Edit", "PUT", `${base()}/editing`, { editing: !state.editing },
  state.editing ? "the setup plays" : "editing the setup: paused at its start");
$("time-left").onchange = () => act("Round time", "PUT", `${base()}/time_left`, { seconds: +$("time-left").value }, `the setup's round time is ${$("time-left").value} s`);
$("speed").onchange = () => act("Speed", "PUT", `${base()}/clock`, { speed: +$("speed").value }, `speed ${$("speed").value}×`);
$("step").onclick = () => act("Step", "POST", `${base()}/step`, { ticks: 16 });
$("reset").onclick = () => act("Restart", "POST", `${base()}/reset`, { new_random: true }, "round restarted");
$("bombsite").onchange = () => act("Bombsite", "PUT", `${base()}/bombsite`, { bombsite: $("bombsite").value }, `bombsite ${$("bombsite").value}`);
$("add-ct").onclick = () => act("+ CT", "POST", `${base()}/players`, { team: "CT" }, "a CT was added");
$("add-t").onclick = () => act("+ T", "POST", `${base()}/players`, { team: "T" }, "a T was added");
$("save-setup").onclick = () => saveScenario("setup", false);
$("save-current").onclick = () => saveScenario("current", false);

async function saveScenario(what, overwrite) {
  const name = $("scenario-name").value;
  try {
    const saved = await request("POST", `${base()}/scenario`, { name, overwrite, what });
    say(`saved the ${what === "setup" ? "setup" : "current state"} as scenario "${saved.name}" (start a session from it under Start)`);
    addStartOption(saved.name);
  } catch (e) {
    const box = say(`Save failed: ${e.message}`, "error");
    if (e.status === 409) {
      const again = document.createElement("button");
      again.textContent = `Overwrite "${name}"`;
      again.onclick = () => { box.remove(); saveScenario(what, true); };
      box.insertBefore(again, box.lastChild);
    }
  }
}

function addStartOption(name) {
  if (![...$("start").options].some((o) => o.value === name)) $("start").add(new Option(name, name));
}

$("record").onclick = async () => {
  if (state.recording) await act("Stop recording", "DELETE", `${base()}/recording`, undefined, "clip saved (see the list below)");
  else await act("Record", "POST", `${base()}/recording`, { max_seconds: 60 }, "recording: up to 60 s");
  listClips();
};

async function listClips() {
  const id = sessionId;
  if (!id) return;
  try {
    const clips = await request("GET", `/api/sessions/${id}/clips`);
    if (id !== sessionId) return;
    $("clips").innerHTML = clips.map((c) => `<li>${c.seconds.toFixed(1)} s ·
      <a href="/api/clips/${c.id}/clip.html" target="_blank">play</a> ·
      <a href="/api/clips/${c.id}/trace.parquet">trace</a> ·
      <a href="/api/clips/${c.id}/clip.viser">.viser</a></li>`).join("");
  } catch (e) { say(`Listing clips failed: ${e.message}`, "error"); }
}

async function refreshLoop() {
  await refresh();
  setTimeout(refreshLoop, REFRESH_MS);
}

async function init() {
  try {
    loadPreview().catch((e) => say(`The map preview failed: ${e.message}`, "error"));
    [sources, legend] = await Promise.all([request("GET", "/api/sources"), request("GET", "/api/legend")]);
    sources = sources.filter((s) => s !== "human");
    $("default-source").innerHTML = sourceOptions("mlmove");
    const scenarios = await request("GET", "/api/scenarios");
    $("start").innerHTML += `<option value="current">current state</option>`;
    [...scenarios.shipped, ...scenarios.saved].forEach(addStartOption);
    if (sessionId) openSession(sessionId); else await newSession();
  } catch (e) {
    say(`Could not start: ${e.message}`, "error");
  }
  refreshLoop();
}
// a session link pasted into this tab opens that session
window.addEventListener("hashchange", () => {
  const id = new URLSearchParams(location.hash.slice(1)).get("session");
  if (id && id !== sessionId) openSession(id);
});
init();
