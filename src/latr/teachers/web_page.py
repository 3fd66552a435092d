"""The page of the browser teaching console (:mod:`latr.teachers.web`): HTML, CSS and script.

One self-contained page (no files from elsewhere, so it works offline). It keeps a websocket to
``/ws``, draws what the server pushes (session, frame, training) and sends the person's
commands: the buttons Start / Stop / Accept / Reject and the keys listed by the server. The
body's ``data-phase`` attribute mirrors the console's phase (for scripts and tests).
"""

PAGE = """<!doctype html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>LATR teaching console</title>
<style>
  body { font-family: system-ui, sans-serif; margin: 0; background: #f4f4f1; color: #222; }
  header { background: #2d3e50; color: #fff; padding: 10px 18px; display: flex;
           justify-content: space-between; align-items: baseline; }
  header h1 { font-size: 20px; margin: 0; }
  #conn { font-size: 14px; }
  #request { display: none; background: #d9382c; color: #fff; font-size: 28px; font-weight: 700;
             padding: 16px 18px; text-align: center; animation: pulse 1.2s infinite; }
  body[data-phase="requested"] #request { display: block; }
  body[data-phase="teaching"] #request, body[data-phase="judging"] #request {
    display: block; animation: none; background: #b35c00; font-size: 20px; }
  @keyframes pulse { 50% { background: #ff5a47; } }
  main { display: grid; grid-template-columns: 500px 1fr; gap: 14px; padding: 14px; }
  section { background: #fff; border-radius: 6px; padding: 10px 14px;
            box-shadow: 0 1px 3px rgba(0,0,0,.15); }
  h2 { font-size: 15px; margin: 4px 0 8px; color: #2d3e50; }
  #scene { width: 480px; height: 270px; background: #eee; display: block; }
  .buttons button { font-size: 16px; padding: 7px 16px; margin: 6px 6px 0 0; border-radius: 4px;
                    border: 1px solid #888; cursor: pointer; }
  .buttons button:disabled { opacity: .35; cursor: default; }
  #start { background: #2e8b57; color: #fff; } #accept { background: #2e6f8b; color: #fff; }
  #reject { background: #a33; color: #fff; }
  #message { margin-top: 8px; min-height: 20px; }
  #reply.error { color: #b00; font-weight: 600; } #reply.ok { color: #276b2e; }
  table { border-collapse: collapse; font-size: 14px; }
  td, th { padding: 2px 10px 2px 0; text-align: left; }
  #history td, #history th { border-bottom: 1px solid #ddd; }
  kbd { border: 1px solid #999; border-radius: 3px; padding: 0 4px; background: #fafafa; }
  #curve { width: 100%; height: 220px; }
</style>
</head>
<body data-phase="connecting">
<header><h1>LATR teaching console</h1><span id="conn">connecting ...</span></header>
<div id="request">The robot asks: <span id="request-text">Help!</span>
  <span id="request-hint"></span></div>
<main>
  <div>
    <section>
      <h2>Scene</h2>
      <img id="scene" alt="the scene during a teaching">
      <div id="teach-status"></div>
      <div class="buttons">
        <button id="start" disabled>Start</button><button id="stop" disabled>Stop</button>
        <button id="accept" disabled>Accept</button><button id="reject" disabled>Reject</button>
      </div>
      <div id="keys"></div>
      <div id="message"></div>
      <div id="reply"></div>
    </section>
  </div>
  <div>
    <section>
      <h2>Learning curve (episode reward; line: mean of the last k)</h2>
      <canvas id="curve" width="800" height="220"></canvas>
    </section>
    <section style="margin-top: 14px">
      <h2>Reward-trend test, demonstrations and estimator</h2>
      <table id="stats"><tbody></tbody></table>
    </section>
    <section style="margin-top: 14px">
      <h2>Teaching history</h2>
      <table id="history"><thead><tr><th>episode</th><th>outcome</th><th>transitions</th>
        <th>return</th><th>seconds</th></tr></thead><tbody></tbody></table>
    </section>
  </div>
</main>
<script>
"use strict";
const $ = (id) => document.getElementById(id);
let ws = null, session = null, training = null, keymap = {};
function fmt(x, digits) {
  if (x === null || x === undefined) return "\\u2013";
  if (typeof x === "string") return x === "inf" ? "\\u221e" : (x === "-inf" ? "-\\u221e" : x);
  return Number.isInteger(x) ? String(x) : x.toFixed(digits === undefined ? 3 : digits);
}
function pct(x) {
  return typeof x === "number" ? (100 * x).toFixed(1) + " %" : fmt(x);
}
function send(command) {
  if (ws && ws.readyState === WebSocket.OPEN) ws.send(JSON.stringify(command));
}
for (const name of ["start", "stop", "accept", "reject"]) {
  $(name).addEventListener("click", () => send({type: name}));
}
document.addEventListener("keydown", (ev) => {
  const control = keymap[ev.key];
  if (control === undefined || !session || session.phase !== "teaching") return;
  ev.preventDefault();
  send({type: "action", action: control.action});
});
function showSession(s) {
  session = s;
  document.body.dataset.phase = s.phase;
  $("request-text").textContent = s.request;
  $("request-hint").textContent = {
    requested: " \\u2014 press Start to teach",
    teaching: " \\u2014 teaching: drive with the keys, Stop to end",
    judging: " \\u2014 was the teaching successful?"}[s.phase] || "";
  for (const name of ["start", "stop", "accept", "reject"]) {
    $(name).disabled = !s.valid.includes(name);
  }
  keymap = {};
  const help = [];
  for (const c of s.controls) {
    keymap[c.key] = c;
    help.push("<kbd>" + c.key + "</kbd> " + c.label);
  }
  $("keys").innerHTML = "keys: " + help.join(", ") + " (" + s.key_hint + "; one frame every " +
    s.frame_seconds + " s)";
  $("message").textContent = s.message;
  $("teach-status").textContent = s.phase === "training" ? "" :
    "request " + s.request_id + (s.episode === null ? "" : " before episode " + s.episode) +
    " \\u2014 frame " + s.frame + ", reward " + fmt(s.reward, 2) +
    (s.detail ? "; " + s.detail : "");
}
function drawCurve(t) {
  const cv = $("curve"), g = cv.getContext("2d");
  g.clearRect(0, 0, cv.width, cv.height);
  const r = t.rewards || [];
  if (!r.length) { g.fillText("no episode finished yet", 10, 20); return; }
  const lo = Math.min(...r, 0), hi = Math.max(...r, 0), span = (hi - lo) || 1;
  const L = 40, B = cv.height - 20, W = cv.width - L - 10, H = B - 10;
  const X = (i) => L + (r.length === 1 ? W / 2 : i * W / (r.length - 1));
  const Y = (v) => B - (v - lo) / span * H;
  g.strokeStyle = "#999"; g.beginPath(); g.moveTo(L, 10); g.lineTo(L, B); g.lineTo(L + W, B);
  g.stroke();
  g.fillStyle = "#444"; g.font = "12px sans-serif";
  g.fillText(fmt(hi, 2), 2, 16); g.fillText(fmt(lo, 2), 2, B); g.fillText("episode " + r.length,
    L + W - 70, cv.height - 4);
  g.strokeStyle = "#ddd"; g.beginPath(); g.moveTo(L, Y(0)); g.lineTo(L + W, Y(0)); g.stroke();
  g.strokeStyle = "rgba(217,56,44,.6)";
  for (const ev of t.teachings || []) {
    const x = X(ev.episode - 1); g.beginPath(); g.moveTo(x, 10); g.lineTo(x, B); g.stroke();
  }
  g.fillStyle = "#2e6f8b";
  r.forEach((v, i) => g.fillRect(X(i) - 1.5, Y(v) - 1.5, 3, 3));
  const k = t.trigger.k;
  g.strokeStyle = "#b35c00"; g.lineWidth = 2; g.beginPath();
  r.forEach((v, i) => {
    const w = r.slice(Math.max(0, i - k + 1), i + 1), m = w.reduce((a, b) => a + b, 0) / w.length;
    if (i === 0) g.moveTo(X(i), Y(m)); else g.lineTo(X(i), Y(m));
  });
  g.stroke(); g.lineWidth = 1;
}
function showTraining(t) {
  training = t;
  const body = $("stats").tBodies[0];
  if (!t.latr) { body.innerHTML = "<tr><td>waiting for the learner ...</td></tr>"; return; }
  const tr = t.trigger, e = t.estimator;
  const rows = [
    ["episode", t.episode],
    ["R_{k;0} (mean of the last k = " + tr.k + ")", fmt(tr.recent)],
    ["R_{2k;k} (mean of the k + 1 before)", fmt(tr.past)],
    ["ratio R_{k;0} / R_{2k;k}", fmt(tr.ratio)],
    ["ir (ask when ratio " + (tr.strict ? "<" : "\\u2264") + " ir)", fmt(tr.ir)],
    ["next check before episode", tr.next_check],
    ["N_demo (updates from demonstrations per update)", t.n_demo],
    ["demonstration transitions", t.demo_transitions],
    ["estimator " + e.kind + " (held-out replay)", e.kind === "accuracy" ? pct(e.score) :
      fmt(e.score)],
    ["estimator vs the teacher's logged actions", pct(e.demo_accuracy)],
    ["requests / stored", t.requests + " / " + t.taught],
    ["teaching budget", t.budget],
  ];
  body.innerHTML = rows.map((row) => "<tr><td>" + row[0] + "</td><td><b>" + row[1] +
    "</b></td></tr>").join("");
  $("history").tBodies[0].innerHTML = (t.teachings || []).map((ev) => "<tr><td>" + ev.episode +
    "</td><td>" + ev.outcome + "</td><td>" + ev.transitions + "</td><td>" +
    fmt(ev.demo_return, 2) + "</td><td>" + fmt(ev.seconds, 1) + "</td></tr>").join("");
  drawCurve(t);
}
function connect() {
  ws = new WebSocket((location.protocol === "https:" ? "wss://" : "ws://") + location.host + "/ws");
  ws.onopen = () => { $("conn").textContent = "connected"; };
  ws.onclose = () => {
    $("conn").textContent = "disconnected (training finished or stopped); reconnecting ...";
    document.body.dataset.phase = "disconnected";
    setTimeout(connect, 2000);
  };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "session") showSession(m);
    else if (m.type === "frame") $("scene").src = m.image;
    else if (m.type === "training") showTraining(m);
    else if (m.type === "ok" || m.type === "error") {
      $("reply").className = m.type; $("reply").textContent = m.message;
    }
  };
}
connect();
</script>
</body>
</html>
"""
