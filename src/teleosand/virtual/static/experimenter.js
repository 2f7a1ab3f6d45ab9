// The experimenter's page: create participants (with the ID the experimenter gives), see
// every session, pause, resume, abort a test, withdraw a participant, save kept trials again.
// Every request carries the key from the page's #key=... (never sent in a URL).

const $ = (id) => document.getElementById(id);
const key = new URLSearchParams(location.hash.slice(1)).get("key");
const state = { data: null, errors: [] };
window.teleosandExperimenter = state;

async function call(path, body) {
  const init = { method: body === undefined ? "GET" : "POST", headers: { "X-Experimenter-Key": key } };
  if (body !== undefined) { init.headers["Content-Type"] = "application/json"; init.body = JSON.stringify(body); }
  const r = await fetch(path, init);
  const reply = await r.json().catch(() => null);
  if (!r.ok) throw new Error(reply?.detail || `${r.status}`);
  return reply;
}

function showError(text) {
  state.errors.push(text);
  const box = $("error");
  box.textContent = text;
  box.hidden = false;
  clearTimeout(showError.timer);
  showError.timer = setTimeout(() => { box.hidden = true; }, 8000);
}

// A success clears an error still shown from an earlier request.
function clearError() {
  clearTimeout(showError.timer);
  $("error").hidden = true;
}

function cell(row, text, cls) {
  const td = document.createElement("td");
  if (cls) td.className = cls;
  if (text instanceof Node) td.append(text); else td.textContent = text;
  row.append(td);
  return td;
}

function button(label, onclick, cls) {
  const b = document.createElement("button");
  b.textContent = label;
  if (cls) b.className = cls;
  b.onclick = onclick;
  return b;
}

function confirmThen(title, text, action) {
  $("confirm-title").textContent = title;
  $("confirm-text").textContent = text;
  const d = $("confirm");
  d.onclose = () => { if (d.returnValue === "ok") action(); };
  d.showModal();
}

async function act(number, action) {
  try { await call(`/api/experimenter/participants/${number}/${action}`, {}); clearError(); }
  catch (e) { showError(`${action} ${number}: ${e.message}`); }
  refresh();
}

function render(data) {
  state.data = data;
  $("protocol").textContent = `protocol ${data.protocol}`;
  const body = $("people").querySelector("tbody");
  body.replaceChildren(...data.participants.map((p) => {
    const tr = document.createElement("tr");
    tr.dataset.number = p.number;
    cell(tr, String(p.number));
    cell(tr, p.label ?? (p.simulated ? "(simulated)" : "-"));
    cell(tr, p.order.map((c, i) => `${i + 1}. ${c}`).join("  "), "order");
    cell(tr, p.status);
    cell(tr, `${p.trials} / ${p.of}`);
    cell(tr, String(p.attempts));
    const page = p.unsaved ? "trial not saved" : p.paused ? "paused" : p.connected ? `open (${p.phase})` : "-";
    cell(tr, page, p.unsaved ? "unsaved" : p.paused ? "paused" : p.connected ? "live" : "");
    const actions = cell(tr, "", "actions");
    const link = button("Link", () => { navigator.clipboard?.writeText(location.origin + p.link); $("add-link").value = location.origin + p.link; $("add-number").textContent = `${p.number} (${p.label ?? "-"})`; $("add-result").hidden = false; });
    actions.append(link);
    if (p.connected && !p.paused) actions.append(button("Pause", () => act(p.number, "pause")));
    if (p.paused) actions.append(button("Resume", () => act(p.number, "resume")));
    if (p.connected && p.phase === "trial") actions.append(button("Abort test", () => confirmThen(
      `Abort participant ${p.number}'s test?`, "The test in progress is dropped (and logged as aborted); they start it again.",
      () => act(p.number, "abort")), "danger"));
    actions.append(button("Withdraw", () => confirmThen(
      `Withdraw participant ${p.number} (${p.label ?? "-"})?`,
      "Everything recorded of this person - trials, samples, answers, comment - is deleted, now and from every later export. This cannot be undone.",
      () => act(p.number, "withdraw")), "danger"));
    return tr;
  }));
  $("withdrawn").textContent = data.withdrawn.length ? `Withdrawn (data deleted): ${data.withdrawn.join(", ")}` : "";
  $("unsaved").hidden = data.unsaved.length === 0;
  $("unsaved-list").replaceChildren(...data.unsaved.map((u) => {
    const li = document.createElement("li");
    li.textContent = `participant ${u.number}, ${u.trial}: ${u.error}` + (u.spilled ? ` (also written to ${u.spilled})` : "");
    return li;
  }));
}

async function refresh() {
  try {
    render(await call("/api/experimenter/state"));
    $("status").textContent = `updated ${new Date().toLocaleTimeString()}`;
  } catch (e) {
    $("status").textContent = `not updated: ${e.message}`;
  }
}

$("add-form").onsubmit = async (e) => {
  e.preventDefault();
  try {
    const p = await call("/api/experimenter/participants", { label: $("add-label").value });
    $("add-number").textContent = `${p.number} (${p.label})`;
    $("add-link").value = location.origin + p.link;
    $("add-result").hidden = false;
    $("add-label").value = "";
    clearError();
  } catch (err) { showError(`not created: ${err.message}`); }
  refresh();
};
$("add-copy").onclick = () => navigator.clipboard?.writeText($("add-link").value);
$("save-again").onclick = async () => {
  try {
    const r = await call("/api/experimenter/save-again", {});
    if (r.failed.length) showError(`still not saved: ${r.failed.map((f) => f.error).join("; ")}`);
    else clearError();
  } catch (e) { showError(e.message); }
  refresh();
};

if (!key) { $("nokey").hidden = false; $("status").textContent = "no key"; }
else { refresh(); setInterval(refresh, 1000); }
