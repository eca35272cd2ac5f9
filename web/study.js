// The study page: fetch this participant's plan, show one scenario's clips at a time, and
// post each ranking (clip ids, most human-like first). The page never learns who played a clip.
"use strict";

const $ = (id) => document.getElementById(id);
let participant = null;
let queue = [];
let total = 0;

async function start() {
  const params = new URLSearchParams(location.search);
  const given = params.get("participant");
  const res = await fetch("/api/plan" + (given ? "?participant=" + encodeURIComponent(given) : ""));
  const body = await res.json();
  if (!res.ok) return say(body.detail, true);
  participant = body.participant;
  params.set("participant", participant);
  history.replaceState(null, "", "?" + params); // a reload keeps the id and the order
  $("participant").textContent = "Participant " + participant;
  total = body.scenarios.length;
  queue = body.scenarios.filter((s) => !body.done.includes(s.name));
  show();
}

function show() {
  const clips = $("clips");
  clips.replaceChildren();
  if (!queue.length) {
    $("progress").textContent = "";
    $("submit").hidden = true;
    return say("All scenarios ranked. Thank you!");
  }
  const scenario = queue[0];
  $("progress").textContent = `Scenario ${total - queue.length + 1} of ${total}`;
  scenario.clips.forEach((id, k) => {
    const card = document.createElement("div");
    card.className = "clip";
    const title = document.createElement("h2");
    title.append(`Clip ${k + 1}`);
    const rank = document.createElement("select");
    rank.dataset.clip = id;
    rank.add(new Option("rank…", ""));
    scenario.clips.forEach((_, r) => rank.add(new Option(String(r + 1), String(r + 1))));
    rank.addEventListener("change", check);
    title.append(rank);
    const frame = document.createElement("iframe");
    frame.src = `/clips/${id}.html`;
    frame.title = `Clip ${k + 1}`;
    card.append(title, frame);
    clips.append(card);
  });
  check();
}

function ranking() {
  // clip ids best first, or null while the ranks are not 1..k each once
  const picks = [...document.querySelectorAll("#clips select")];
  const ranks = picks.map((s) => Number(s.value));
  const complete = ranks.every((r) => r > 0) && new Set(ranks).size === ranks.length;
  if (!complete) return null;
  return picks.map((s, i) => [ranks[i], s.dataset.clip]).sort((a, b) => a[0] - b[0]).map((p) => p[1]);
}

function check() {
  const ok = ranking() !== null;
  $("submit").disabled = !ok;
  say(ok ? "" : "Give every clip a different rank (1 = most human-like).");
}

async function submit() {
  const order = ranking();
  if (!order) return;
  $("submit").disabled = true;
  const res = await fetch("/api/responses", {
    method: "POST",
    headers: { "Content-Type": "application/json" },
    body: JSON.stringify({ participant, scenario: queue[0].name, ranking: order }),
  });
  if (!res.ok) {
    const body = await res.json();
    $("submit").disabled = false;
    return say(typeof body.detail === "string" ? body.detail : JSON.stringify(body.detail), true);
  }
  queue.shift();
  window.scrollTo(0, 0);
  show();
}

function say(text, error = false) {
  $("message").textContent = text;
  $("message").className = error ? "error" : "";
}

$("submit").addEventListener("click", submit);
start();
