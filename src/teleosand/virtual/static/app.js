// The page's logic: one websocket to the server, which runs the session. The page shows the
// step the server says (slides, trial introductions, the running trial, the questionnaire)
// and has its input clock (input-clock.js, a worker with its own websocket) send the
// operator's input at the trial's `input_rate` while a trial runs, independent of rendering:
// a slow or stalled renderer must not starve the server's watchdog and lift the pad. The resume
// token lives in localStorage, so a reloaded or reopened tab continues the session.
// Server text is put in the page with textContent only, never as HTML. Keyboard and gamepad
// readings go the same way as the mouse's (input.js, then the input clock); finishing a test
// early, by the button, Enter or the gamepad's Start, asks to confirm first.

import { SandingScene } from "./scene.js";
import { CANCEL_BUTTON, CONFIRM_BUTTON, FINISH_BUTTON, InputDevice } from "./input.js";
import { SanderNoise } from "./noise.js";

const TOKEN_KEY = "teleosand-token";
const $ = (id) => document.getElementById(id);
const panels = ["landing", "slide", "intro", "trial", "questionnaire", "done"];

// The page's state, readable by tests and by an experimenter in the console.
const state = { token: null, participant: null, view: null, setup: null, lastFrame: null,
  frames: 0, saved: [], errors: [], connected: false, sent: 0, inputTimes: [] };
window.teleosand = state;

let ws = null;
let scene = null;
let device = null;
let inputPoll = null;
let noise = null;
// Readings older than this (s) are not sent again by the input clock.
const HOLD = 1.0;
const clock = new Worker(new URL("./input-clock.js", import.meta.url));
clock.onmessage = (e) => {
  if (e.data.type === "sent") {
    state.inputTimes.push(e.data.at);
    if (state.inputTimes.length > 2000) state.inputTimes.splice(0, 1000);
  } else if (e.data.type === "error") {
    state.errors.push(e.data);
  }
};

function show(id) {
  for (const p of panels) $(p).hidden = p !== id;
}

function send(msg) {
  if (ws && ws.readyState === WebSocket.OPEN) { ws.send(JSON.stringify(msg)); state.sent++; }
}

// Routine events of a session, told calmly; the rest are problems, in red. Either way the
// participant reads the server's sentence, not its code.
const ROUTINE = new Set(["aborted", "taken-over", "paused"]);

function showError(text, routine = false) {
  const box = $("error");
  box.textContent = text.charAt(0).toUpperCase() + text.slice(1) + (/[.!?]$/.test(text) ? "" : ".");
  box.classList.toggle("calm", routine);
  box.setAttribute("role", routine ? "status" : "alert");
  box.hidden = false;
  clearTimeout(showError.timer);
  showError.timer = setTimeout(() => { box.hidden = true; }, 6000);
}

// The connection: lost, it is tried again with a growing delay (0.5 s doubling to 8 s) and
// the same token, and until then an overlay covers the page and its controls are inert. A
// session taken over by another page, or withdrawn, is not reconnected.
const RETRY_FIRST = 500, RETRY_MAX = 8000;
let retry = RETRY_FIRST;
let ended = null; // why the connection must not be tried again, or null

function offline(title, text) {
  $("offline-title").textContent = title;
  $("offline-text").textContent = text;
  $("offline").hidden = false;
  document.querySelector("main").inert = true;
  $("hud-finish").disabled = true;
  confirmFinish(false);
}

function online() {
  $("offline").hidden = true;
  document.querySelector("main").inert = false;
  $("hud-finish").disabled = false;
}

function connect(token) {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  ws = new WebSocket(`${scheme}://${location.host}/ws`);
  ws.onopen = () => {
    state.connected = true;
    retry = RETRY_FIRST;
    $("status").textContent = "connected";
    online();
    send({ type: "hello", token: state.token || token });
  };
  ws.onclose = (e) => {
    state.connected = false;
    clock.postMessage({ type: "stop" });
    state.setup = null;
    stopNoise();
    if (e.code === 4001) ended = "taken-over";
    if (e.code === 4002) ended = "withdrawn";
    if (ended === "taken-over") {
      $("status").textContent = "continued in another window";
      offline("This session continues in another window",
        "It was opened in another browser window or tab, and goes on there. Close this one.");
      return;
    }
    if (ended) { $("status").textContent = "ended"; return; }
    $("status").textContent = "disconnected - reconnecting";
    offline("Connection lost",
      "The connection to the server was lost. Reconnecting… The test in progress will start again; earlier tests are saved.");
    state.reconnects = (state.reconnects || 0) + 1;
    setTimeout(() => connect(token), retry);
    retry = Math.min(RETRY_MAX, 2 * retry);
  };
  ws.onmessage = (e) => onMessage(JSON.parse(e.data));
}

function onMessage(msg) {
  switch (msg.type) {
    case "session":
      state.token = msg.token;
      state.participant = msg.participant;
      localStorage.setItem(TOKEN_KEY, msg.token);
      $("participant").textContent = `participant ${msg.participant}`;
      break;
    case "view":
      state.view = msg;
      render(msg);
      break;
    case "trial":
      state.setup = msg;
      startTrial(msg);
      break;
    case "frame":
      state.lastFrame = msg;
      state.frames++;
      if (scene) scene.update(msg);
      if (noise) { noise.update(msg); state.audio = noise.state; }
      hud(msg);
      break;
    case "saved":
      state.saved.push(msg.trial_id);
      break;
    case "error":
      state.errors.push(msg);
      if (msg.code === "taken-over") ended = "taken-over";
      if (msg.code === "unknown-session") {
        // A link the server does not know (any more: withdrawn, or from another study) says
        // so, and nothing else; the landing page's own text is for a visit without a link.
        localStorage.removeItem(TOKEN_KEY);
        $("landing-join").textContent = "This link is no longer valid. Please ask the experimenter.";
        $("status").textContent = "link not valid";
        show("landing");
      } else {
        showError(msg.message, ROUTINE.has(msg.code));
      }
      break;
  }
}

function paragraphs(container, texts) {
  container.replaceChildren(...texts.map((t) => { const p = document.createElement("p"); p.textContent = t; return p; }));
}

function render(view) {
  if (view.step !== "trial") { state.setup = null; stopNoise(); confirmFinish(false); }
  switch (view.step) {
    case "slide": {
      show("slide");
      $("slide-title").textContent = view.title;
      paragraphs($("slide-text"), view.paragraphs);
      const consent = view.kind === "consent";
      $("slide-agree").hidden = !consent;
      $("slide-decline").hidden = !consent;
      $("slide-next").hidden = consent;
      break;
    }
    case "trial-intro": {
      show("intro");
      $("intro-title").textContent = view.title;
      const method = view.method ? ` Control: ${view.method}.` : "";
      const practice = view.kind === "practice" ? " This practice is not recorded in the results." : "";
      const over = view.show_oversanded ? "" : " In this test, red does not show where you sand too far.";
      $("intro-text").textContent = `${view.part_title}, up to ${Math.round(view.duration)} s.${method}${over}${practice} Press Start when you are ready.`;
      $("intro-start").disabled = false;
      break;
    }
    case "trial":
      show("trial");
      break;
    case "questionnaire":
      show("questionnaire");
      buildQuestionnaire(view);
      break;
    case "notice":  // the session waits for the experimenter, or has ended
      show("slide");
      $("slide-title").textContent = view.title;
      paragraphs($("slide-text"), view.paragraphs);
      for (const b of ["slide-agree", "slide-decline", "slide-next"]) $(b).hidden = true;
      break;
    case "done":
      show("done");
      $("done-text").textContent = view.declined
        ? "You chose not to take part. Nothing but that choice has been recorded."
        : "Your session is complete and saved.";
      break;
  }
}

function startTrial(setup) {
  show("trial");
  if (!scene) {
    scene = new SandingScene($("view3d"));
    device = new InputDevice($("view3d"), (x, y) => scene.pointerToPartX(x, y));
    for (const ev of ["pointermove", "pointerdown", "pointerup", "wheel", "keydown", "keyup"]) {
      window.addEventListener(ev, () => { if (inputPoll) readDevice(); });
    }
  }
  scene.setup(setup);
  state.scene = scene;
  device.enabled = true;
  device.pressed(); // buttons already held do not count as presses
  $("hud-finish").hidden = !setup.allow_finish;
  $("hud-title").textContent = setup.title;
  $("hud-part").textContent = setup.part.title;
  legend(setup);
  stopNoise();
  if (setup.noise) {
    noise = new SanderNoise(setup.orbital_speed, setup.max_force);
    noise.resume();
    state.audio = noise.state;
  }
  const rate = setup.input_rate || 60;
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  clock.postMessage({ type: "start", url: `${scheme}://${location.host}/ws`, token: state.token, rate, hold: HOLD });
  clearInterval(inputPoll);
  inputPoll = setInterval(readDevice, 1000 / rate);
  readDevice();
}

// The legend's words: the layers of the test article, or, on a part filled with fairing
// compound (the trial's `surface`), what remains of the filler down to the surface.
const LEGEND_LAYERS = { start: "Not yet sanded", goal: "Sanded to the goal", oversanded: "Sanded too far",
  outside: "Not shown" };
const LEGEND_SURFACE = { filler: "Filler to sand off (darker: thicker)", goal: "Down to the surface",
  oversanded: "Sanded below the surface", unknown: "Not known", outside: "Not shown" };

function legend(setup) {
  const surface = setup.surface;
  const words = surface ? LEGEND_SURFACE : LEGEND_LAYERS;
  for (const li of $("legend").children) {
    const key = li.dataset.colour;
    const swatch = li.querySelector("i");
    if (key === "filler") {
      swatch.style.background = surface
        ? `linear-gradient(90deg, ${surface.colours.filler_thin}, ${surface.colours.filler_thick})` : "";
    } else if (key === "unknown") {
      swatch.style.background = surface ? surface.colours.unknown : "";
    } else {
      swatch.style.background = setup.colours[key];
    }
    if (words[key]) li.lastChild.textContent = words[key];
    if (key === "start") li.hidden = Boolean(surface);
    if (key === "filler") li.hidden = !surface;
    if (key === "unknown") li.hidden = !(surface && surface.holes);
    if (key === "oversanded") li.hidden = !(surface || setup.show_oversanded);  // always on filler
    if (key === "outside") li.hidden = setup.view === "whole-part";
  }
}

// Read the device (as often as the main thread is free) and hand it to the input clock.
function readDevice() {
  if (!state.setup || state.view?.step === "questionnaire") {
    clearInterval(inputPoll);
    inputPoll = null;
    device.enabled = false;
    clock.postMessage({ type: "stop" });
    return;
  }
  const r = device.read();
  clock.postMessage({ type: "reading", reading: { stick: r.stick, target_x: r.target_x, trigger: r.trigger, source: r.source } });
  $("hud-device").textContent = DEVICE_HINTS[r.source];
  $("hud-trigger").style.width = `${Math.round(100 * r.trigger)}%`;
  for (const b of device.pressed()) {
    if (!$("finish-confirm").hidden) {
      if (b === CONFIRM_BUTTON || b === FINISH_BUTTON) finish();
      else if (b === CANCEL_BUTTON) confirmFinish(false);
    } else if (b === FINISH_BUTTON) {
      askFinish();
    }
  }
}

const DEVICE_HINTS = {
  mouse: "Mouse: move to steer, hold the left button to press, wheel: how hard",
  keyboard: "Keyboard: \u2190 \u2192 or A D to move, space to press, + \u2212: how hard",
  gamepad: "Gamepad: left stick to move, right trigger to press, Start to finish",
};

function hud(frame) {
  $("hud-time").textContent = `${Math.ceil(frame.remaining)} s left`;
  const duration = state.setup?.duration || 1;
  $("hud-progress").style.width = `${(100 * (1 - frame.remaining / duration)).toFixed(1)}%`;
  const pressed = Boolean(frame.contact);
  const cue = $("hud-contact");
  if (cue.dataset.contact !== (pressed ? "pressed" : "lifted")) {
    cue.dataset.contact = pressed ? "pressed" : "lifted";
    cue.querySelector("b").textContent = pressed ? "On the part" : "Lifted";
  }
  const maxForce = state.setup?.max_force || 1;
  $("hud-force").style.width = `${Math.min(100, Math.round((100 * frame.force) / maxForce))}%`;
}

function stopNoise() {
  if (noise) { noise.stop(); state.audio = noise.state; noise = null; }
}

// Finishing early: asked, then confirmed (or not) by the button, the keys or the gamepad.
function confirmFinish(open) {
  $("finish-confirm").hidden = !open;
  state.confirming = open;
}
function askFinish() {
  if (!state.setup || !state.setup.allow_finish || !state.connected) return;
  confirmFinish(true);
}
function finish() {
  if (!state.setup) return;
  confirmFinish(false);
  send({ type: "finish" });
}
// Enter presses Start on a test's introduction, unless another control has the focus (it
// takes its own Enter) or the key is held from the Enter that finished the last test.
window.addEventListener("keydown", (e) => {
  if (e.code !== "Enter" && e.code !== "NumpadEnter") return;
  if (state.view?.step !== "trial-intro" || $("intro").hidden || e.repeat) return;
  const focus = document.activeElement;
  if (focus && focus !== document.body && focus !== $("intro-start")) return;
  e.preventDefault();
  if (!$("intro-start").disabled) $("intro-start").click();
});
window.addEventListener("keydown", (e) => {
  if (state.view?.step !== "trial" || !state.setup) return;
  if (e.code === "Enter" || e.code === "NumpadEnter") {
    e.preventDefault();
    if ($("finish-confirm").hidden) askFinish(); else finish();
  } else if (e.code === "Escape") {
    confirmFinish(false);
  }
  if (noise) noise.resume();
});

function buildQuestionnaire(view) {
  const form = $("q-form");
  const inputs = [];
  const sets = view.comparisons.map((c) => {
    const fs = document.createElement("fieldset");
    const legend = document.createElement("legend");
    legend.textContent = `${c.title}: test A = test ${c.test_a}, test B = test ${c.test_b}`;
    fs.append(legend);
    for (const s of view.statements) {
      const q = document.createElement("div");
      q.className = "statement";
      q.textContent = s.text;
      const scale = document.createElement("div");
      scale.className = "scale";
      view.scale.forEach((label, k) => {
        const l = document.createElement("label");
        const r = document.createElement("input");
        r.type = "radio";
        r.name = `${c.id}\u0000${s.id}`;
        r.value = String(k + 1);
        r.dataset.comparison = c.id;
        r.dataset.statement = s.id;
        r.addEventListener("change", check);
        inputs.push(r);
        const t = document.createElement("span");
        t.textContent = label;
        l.append(r, t);
        scale.append(l);
      });
      fs.append(q, scale);
    }
    return fs;
  });
  form.replaceChildren(...sets);
  $("q-comment").hidden = !view.comments;
  $("q-comment-label").hidden = !view.comments;
  const needed = view.comparisons.length * view.statements.length;
  function check() {
    $("q-submit").disabled = inputs.filter((r) => r.checked).length < needed;
  }
  check();
  $("q-submit").onclick = () => {
    const answers = inputs.filter((r) => r.checked).map((r) => ({
      comparison: r.dataset.comparison, statement: r.dataset.statement, value: Number(r.value) }));
    $("q-submit").disabled = true;
    send({ type: "answers", answers, comment: $("q-comment").value });
  };
}

$("slide-agree").onclick = () => send({ type: "consent", agree: true });
$("slide-decline").onclick = () => send({ type: "consent", agree: false });
$("slide-next").onclick = () => send({ type: "next" });
$("intro-start").onclick = () => { $("intro-start").disabled = true; send({ type: "next" }); };
$("hud-finish").onclick = () => askFinish();
$("finish-yes").onclick = () => finish();
$("finish-no").onclick = () => confirmFinish(false);
$("done-new").onclick = () => { localStorage.removeItem(TOKEN_KEY); location.href = location.pathname; };

// A token in the URL (?resume=...) or in localStorage continues that session.
const fromUrl = new URL(location.href).searchParams.get("resume");
const stored = fromUrl || localStorage.getItem(TOKEN_KEY);
if (stored) connect(stored);
else { show("landing"); $("status").textContent = "ready"; }
