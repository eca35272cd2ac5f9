// The study page: consent, then one scenario's clips at a time; a clip's rank can be given once
// it has played to its end, and each ranking is posted with the on-screen order and the watch
// times. The page never learns who played a clip; the token in the link names the participant.
"use strict";

const $ = (id) => document.getElementById(id);
const token = new URLSearchParams(location.search).get("token") || "";
const POLL_MS = 250;
const MAX_STEP = 1.5; // s of playback one poll may add (more is a jump, not watching)
let queue = [];
let total = 0;
let watchers = [];

async function call(method, path, body) {
  const res = await fetch(path, {
    method,
    headers: body ? { "Content-Type": "application/json" } : {},
    body: body ? JSON.stringify(body) : undefined,
  });
  const data = await res.json().catch(() => ({ detail: `${res.status} ${res.statusText}` }));
  if (!res.ok) throw new Error(typeof data.detail === "string" ? data.detail : JSON.stringify(data.detail));
  return data;
}

function show(id) {
  for (const s of document.querySelectorAll("section")) s.hidden = s.id !== id;
}

async function start() {
  try {
    const intro = await call("GET", "/api/intro?token=" + encodeURIComponent(token));
    if (intro.completion_code) return finish(intro.completion_code);
    if (intro.declined) return say("You chose not to take part. Thank you for your time.");
    if (intro.consented) return plan();
    consentPage(intro);
  } catch (err) {
    say(err.message, true);
  }
}

function consentPage(intro) {
  $("consent-text").textContent = intro.consent;
  $("instructions-text").textContent = intro.instructions;
  const choices = intro.experience_choices || [];
  if (intro.experience_question && choices.length) {
    $("experience").hidden = false;
    $("experience-question").textContent = intro.experience_question;
    for (const choice of choices) {
      const label = document.createElement("label");
      const radio = document.createElement("input");
      Object.assign(radio, { type: "radio", name: "experience", value: choice });
      label.append(radio, " " + choice);
      $("experience").append(label);
    }
  }
  show("consent");
  $("agree").onclick = () => answerConsent(true, choices.length > 0);
  $("decline").onclick = () => answerConsent(false, false);
}

async function answerConsent(agree, needsExperience) {
  const picked = document.querySelector("input[name=experience]:checked");
  if (needsExperience && !picked) return say("Please answer the experience question first.", true);
  try {
    await call("POST", "/api/consent", { token, agree, experience: picked ? picked.value : null });
  } catch (err) {
    return say(err.message, true);
  }
  if (!agree) {
    show("none");
    return say("You chose not to take part. Thank you for your time.");
  }
  say("");
  plan();
}

async function plan() {
  try {
    const body = await call("GET", "/api/plan?token=" + encodeURIComponent(token));
    total = body.scenarios.length;
    queue = body.scenarios.filter((s) => !body.done.includes(s.name));
    scenarioPage();
  } catch (err) {
    say(err.message, true);
  }
}

function scenarioPage() {
  for (const w of watchers) clearInterval(w.timer);
  watchers = [];
  const clips = $("clips");
  clips.replaceChildren();
  const scenario = queue[0];
  const number = total - queue.length + 1;
  $("progress-bar").max = total;
  $("progress-bar").value = number - 1;
  $("progress-text").textContent = `Scenario ${number} of ${total}`;
  $("ranking-hint").textContent =
    `The same start of a round, played ${scenario.clips.length} times. Watch each clip to its end ` +
    `(${scenario.seconds.toFixed(1)} s), then rank them: 1 = most human-like.`;
  scenario.clips.forEach((id, k) => clips.append(clipCard(id, k, scenario)));
  show("ranking");
  check();
}

function clipCard(id, k, scenario) {
  const card = document.createElement("div");
  card.className = "clip";
  const title = document.createElement("h2");
  const status = document.createElement("span");
  status.className = "watch";
  const rank = document.createElement("select");
  rank.dataset.clip = id;
  rank.disabled = true;
  rank.add(new Option("rank…", ""));
  scenario.clips.forEach((_, r) => rank.add(new Option(String(r + 1), String(r + 1))));
  rank.addEventListener("change", check);
  title.append(`Clip ${k + 1}`, status, rank);
  const frame = document.createElement("iframe");
  frame.src = `/clips/${id}.html?token=${encodeURIComponent(token)}`;
  frame.title = `Clip ${k + 1}`;
  card.append(title, frame);
  watchers.push(watch(id, frame, status, rank, scenario.seconds));
  return card;
}

function watch(id, frame, status, rank, seconds) {
  // Follows the clip's playback position (viser's timeline slider): the playback seconds that
  // passed at normal steps, and whether the clip reached its end after most of it was seen.
  const w = { id, seconds: 0, ended: false, last: null };
  status.textContent = "loading…";
  w.timer = setInterval(() => {
    const slider = frame.contentDocument && frame.contentDocument.querySelector("[role=slider]");
    const now = slider ? Number(slider.getAttribute("aria-valuenow")) : NaN;
    const end = slider ? Number(slider.getAttribute("aria-valuemax")) : NaN;
    if (!Number.isFinite(now) || !(end > 0)) return;
    if (w.last !== null) {
      const step = now - w.last;
      if (step > 0 && step <= MAX_STEP) w.seconds += step;
      const atEnd = now >= end - 0.3 || (step < 0 && w.last >= end - MAX_STEP);
      if (atEnd && w.seconds >= 0.9 * seconds) w.ended = true;
    }
    w.last = now;
    status.className = w.ended ? "watch done" : "watch";
    status.textContent = w.ended ? "watched ✓" : `watching ${Math.min(w.seconds, seconds).toFixed(1)} / ${seconds.toFixed(1)} s`;
    if (w.ended && rank.disabled) {
      rank.disabled = false;
      check();
    }
  }, POLL_MS);
  return w;
}

function ranking() {
  // clip ids best first, or null while the ranks are not 1..k each once
  const picks = [...document.querySelectorAll("#clips select")];
  const ranks = picks.map((s) => Number(s.value));
  if (!ranks.every((r) => r > 0) || new Set(ranks).size !== ranks.length) return null;
  return picks.map((s, i) => [ranks[i], s.dataset.clip]).sort((a, b) => a[0] - b[0]).map((p) => p[1]);
}

function check() {
  const watched = watchers.every((w) => w.ended);
  const order = ranking();
  $("submit").disabled = !(watched && order);
  if (!watched) say("Watch every clip to its end; then its rank can be chosen.");
  else say(order ? "" : "Give every clip a different rank (1 = most human-like).");
}

async function submit() {
  const order = ranking();
  if (!order) return;
  $("submit").disabled = true;
  const shown = [...document.querySelectorAll("#clips select")].map((s) => s.dataset.clip);
  const watched = Object.fromEntries(watchers.map((w) => [w.id, { seconds: w.seconds, ended: w.ended }]));
  try {
    const body = await call("POST", "/api/responses", {
      token, scenario: queue[0].name, ranking: order, shown, watch: watched,
    });
    if (body.completion_code) return finish(body.completion_code);
  } catch (err) {
    $("submit").disabled = false;
    return say(err.message, true);
  }
  queue.shift();
  window.scrollTo(0, 0);
  scenarioPage();
}

function finish(code) {
  for (const w of watchers) clearInterval(w.timer);
  $("clips").replaceChildren();
  $("code").textContent = code;
  show("finished");
  say("");
}

function say(text, error = false) {
  $("message").textContent = text;
  $("message").className = error ? "error" : "";
}

$("submit").addEventListener("click", submit);
if (!token) say("This study needs the invitation link you were given (it carries your token).", true);
else start();
