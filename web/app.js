// The sandbox page: drives the JSON API, embeds the session's viser viewer, and while the user
// controls a player captures keys and mouse (capture phase, on the page and inside the viewer,
// so viser's camera keys do not fire) and streams the held state at 60 Hz.
"use strict";

const KEYMAP = { KeyW: "w", KeyA: "a", KeyS: "s", KeyD: "d", ShiftLeft: "shift", ShiftRight: "shift",
  ControlLeft: "ctrl", ControlRight: "ctrl", Space: "space", KeyE: "e", KeyR: "r" };
const SENSITIVITY = 0.15; // degrees per pixel of mouse movement
const $ = (id) => document.getElementById(id);

let sessionId = new URLSearchParams(location.hash.slice(1)).get("session") || localStorage.getItem("session");
let state = null;
let sources = []; // movement sources a player can be given (GET /api/sources; "human" is Play)
const control = { name: null, worker: null, keys: new Set(), fire: false }; // the held state; a worker streams it

async function api(method, path, body) {
  const response = await fetch(path, {
    method, headers: { "Content-Type": "application/json" },
    body: body === undefined ? undefined : JSON.stringify(body),
  });
  if (response.status === 204) return null;
  const data = await response.json();
  if (!response.ok) {
    const detail = typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail);
    $("error").textContent = `${method} ${path}: ${detail}`;
    throw new Error(detail);
  }
  $("error").textContent = "";
  return data;
}

function sourceOptions(value) {
  return sources.map((s) => `<option${s === value ? " selected" : ""}>${s}</option>`).join("");
}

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
  const created = await api("POST", "/api/sessions", body);
  openSession(created.id);
}

function openSession(id) {
  sessionId = id;
  localStorage.setItem("session", id);
  location.hash = `session=${id}`;
  $("session-id").textContent = `id ${id}`;
  $("viewer").src = `/viewer/${id}/`;
  $("download-scenario").href = `/api/sessions/${id}/scenario`;
  refresh();
}

async function refresh() {
  if (!sessionId) return;
  try {
    state = await api("GET", `/api/sessions/${sessionId}`);
  } catch (e) {
    sessionId = null;
    localStorage.removeItem("session");
    return;
  }
  $("clock").textContent = `tick ${state.tick} · ${state.seconds_to_explosion.toFixed(1)} s to explosion` +
    (state.result ? ` · ${state.result.winner} won (${state.result.reason})` : "") +
    (state.paused ? " · paused" : "");
  $("pause").textContent = state.paused ? "Play" : "Pause";
  $("record").textContent = state.recording ? "Stop recording" : "Record clip";
  $("bombsite").value = state.bombsite;
  drawPlayers();
}

function drawPlayers() {
  const rows = state.players.map((p) => {
    const human = p.source === "human";
    return `<tr class="${p.team} ${p.alive ? "" : "dead"} ${control.name === p.name ? "controlling" : ""}">
      <td>${p.name}</td><td>${Math.round(p.health)}</td><td>${p.place || ""}</td>
      <td>${human ? "human" : `<select data-player="${p.name}" class="source">${sourceOptions(p.source)}</select>`}</td>
      <td><button data-take="${p.name}">${control.name === p.name ? "Release" : "Play"}</button></td>
      <td><button data-remove="${p.name}" title="remove">✕</button></td></tr>`;
  });
  const body = $("players").querySelector("tbody");
  if (document.activeElement && body.contains(document.activeElement)) return; // mid-edit
  body.innerHTML = rows.join("");
}

$("players").addEventListener("change", async (event) => {
  const name = event.target.dataset.player;
  if (name) await api("PUT", `/api/sessions/${sessionId}/players/${name}/source`, { source: event.target.value });
  event.target.blur();
  refresh();
});

$("players").addEventListener("click", async (event) => {
  const take = event.target.dataset.take, remove = event.target.dataset.remove;
  if (take) control.name === take ? releaseControl() : takeControl(take);
  if (remove) { await api("DELETE", `/api/sessions/${sessionId}/players/${remove}`); refresh(); }
});

// --- playing as a player --------------------------------------------------------------------
function takeControl(name) {
  releaseControl();
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const worker = new Worker("/web/control-worker.js");
  Object.assign(control, { name, worker, keys: new Set(), fire: false });
  worker.onmessage = (event) => {
    if (event.data.type === "closed" && control.worker === worker) releaseControl();
    else if (event.data.type === "reply" && event.data.data.error) $("error").textContent = event.data.data.error;
  };
  worker.postMessage({ type: "open", url: `${scheme}://${location.host}/api/sessions/${sessionId}/control/${name}` });
  $("control-status").textContent = `controlling ${name}: W A S D, shift walk, ctrl crouch, space jump, E defuse, R reload; click the view to aim and fire, Esc to stop`;
  refresh();
}

function releaseControl() {
  if (control.worker) { control.worker.postMessage({ type: "close" }); control.worker.terminate(); }
  Object.assign(control, { name: null, worker: null });
  $("control-status").textContent = "";
  const doc = viewerDocument();
  if (doc && doc.pointerLockElement) doc.exitPointerLock();
  refresh();
}

function sendState() {
  if (control.worker) control.worker.postMessage({ type: "state", keys: [...control.keys], fire: control.fire });
}

function onKey(event) {
  if (!control.name) return;
  const key = KEYMAP[event.code];
  if (!key) { if (event.code === "Escape") releaseControl(); return; }
  event.preventDefault();
  event.stopImmediatePropagation();
  const held = control.keys.has(key);
  if (event.type === "keydown") control.keys.add(key); else control.keys.delete(key);
  if (held !== control.keys.has(key)) sendState();
}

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
  for (const type of ["mousedown", "mouseup", "mousemove", "pointerdown", "pointerup", "pointermove", "wheel"]) {
    target.addEventListener(type, (e) => (e.type.startsWith("mouse") ? onMouse(e) : control.name && e.stopImmediatePropagation()), true);
  }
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
  await api("DELETE", `/api/sessions/${sessionId}`);
  sessionId = null; localStorage.removeItem("session"); $("viewer").src = "about:blank";
};
$("pause").onclick = async () => { await api("PUT", `/api/sessions/${sessionId}/clock`, { paused: !state.paused }); refresh(); };
$("speed").onchange = async () => { await api("PUT", `/api/sessions/${sessionId}/clock`, { speed: +$("speed").value }); refresh(); };
$("step").onclick = async () => { await api("POST", `/api/sessions/${sessionId}/step`, { ticks: 16 }); refresh(); };
$("reset").onclick = async () => { await api("POST", `/api/sessions/${sessionId}/reset`, { new_random: true }); refresh(); };
$("bombsite").onchange = async () => { await api("PUT", `/api/sessions/${sessionId}/bombsite`, { bombsite: $("bombsite").value }); refresh(); };
$("add-ct").onclick = async () => { await api("POST", `/api/sessions/${sessionId}/players`, { team: "CT" }); refresh(); };
$("add-t").onclick = async () => { await api("POST", `/api/sessions/${sessionId}/players`, { team: "T" }); refresh(); };
$("save-scenario").onclick = async () => {
  const saved = await api("POST", `/api/sessions/${sessionId}/scenario`, { name: $("scenario-name").value });
  $("error").textContent = `saved as scenario "${saved.name}"`;
};
$("record").onclick = async () => {
  if (state.recording) await api("DELETE", `/api/sessions/${sessionId}/recording`);
  else await api("POST", `/api/sessions/${sessionId}/recording`, { max_seconds: 60 });
  refresh(); listClips();
};

async function listClips() {
  if (!sessionId) return;
  const clips = await api("GET", `/api/sessions/${sessionId}/clips`);
  $("clips").innerHTML = clips.map((c) => `<li>${c.seconds.toFixed(1)} s ·
    <a href="/api/clips/${c.id}/clip.html" target="_blank">play</a> ·
    <a href="/api/clips/${c.id}/trace.parquet">trace</a> ·
    <a href="/api/clips/${c.id}/clip.viser">.viser</a></li>`).join("");
}

async function init() {
  sources = (await api("GET", "/api/sources")).filter((s) => s !== "human");
  $("default-source").innerHTML = sourceOptions("mlmove");
  const scenarios = await api("GET", "/api/scenarios");
  $("start").innerHTML += `<option value="current">current state</option>` +
    [...scenarios.shipped, ...scenarios.saved].map((s) => `<option>${s}</option>`).join("");
  if (sessionId) openSession(sessionId); else await newSession();
  listClips();
  setInterval(refresh, 500);
}
init();
