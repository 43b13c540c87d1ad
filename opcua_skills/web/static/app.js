// opcua-skills dashboard: the live tree, devices, skills, event log and operator panel.
// Plain JavaScript, no libraries, no build step. The server pushes "session", "devices",
// "tree" and "log" as server-sent events (/api/events); actions are JSON POSTs (/api/...).
"use strict";

const $ = (id) => document.getElementById(id);
const S = { session: null, devices: [], canAct: false, stream: null, treeKey: "", treeEls: [], deviceKeys: new Map() };
window.dashboard = { treeUpdates: 0, deviceUpdates: 0, logEntries: 0 };  // for tests and the benchmark

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k === "class") e.className = v;
    else if (k === "text") e.textContent = v;
    else if (k.startsWith("data-")) e.setAttribute(k, v);
    else if (k === "hidden" || k === "disabled") e[k] = Boolean(v);
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c !== null && c !== undefined) e.append(c);
  return e;
}

function fmt(v) {
  if (v === null || v === undefined) return "–";
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : v.toFixed(4);
  if (typeof v === "boolean") return v ? "true" : "false";
  if (Array.isArray(v)) return "[" + v.map(fmt).join(", ") + "]";
  return String(v);
}

function toast(text, bad) {
  const t = $("toast");
  t.textContent = text;
  t.className = bad ? "bad" : "";
  t.hidden = false;
  clearTimeout(toast.timer);
  toast.timer = setTimeout(() => { t.hidden = true; }, 4000);
}

async function post(path, body) {
  const r = await fetch(path, { method: "POST", credentials: "same-origin",
    headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  let data = {};
  try { data = await r.json(); } catch (_) { /* no body */ }
  if (r.status === 401) showLogin("your session has expired; log in again");
  if (!r.ok) throw new Error(data.error || `${r.status} ${r.statusText}`);
  return data;
}

async function act(path, body, what) {
  try {
    await post(path, body);
    toast(what);
  } catch (err) {
    toast(`${what}: ${err.message}`, true);
    throw err;
  }
}

// -- session and login ----------------------------------------------------------------------

function setSession(s) {
  S.session = s;
  S.canAct = Boolean(s.can_act);
  $("title").textContent = s.title || "opcua-skills";
  document.title = `${s.title || "opcua-skills"} – dashboard`;
  $("who").textContent = s.secure ? (s.user ? `${s.user} (${(s.role || "").toLowerCase()})` : "") : "open mode (local)";
  $("logout").hidden = !(s.secure && s.user);
  applyRights();
}

function applyRights() {
  document.body.dataset.canAct = S.canAct ? "yes" : "no";
  for (const b of document.querySelectorAll("button[data-method], button[data-command], button[data-form-method], #req-confirm, #req-cancel")) {
    b.disabled = !S.canAct;
    b.title = S.canAct ? "" : "observers see only";
  }
}

function showLogin(message) {
  $("login").hidden = false;
  $("login-error").textContent = message || "";
  if (S.stream) { S.stream.close(); S.stream = null; }
  setLink(false, "logged out");
}

async function refreshSession() {
  const r = await fetch("/api/session", { credentials: "same-origin" });
  const s = await r.json();
  setSession(s);
  if (s.secure && !s.user) { showLogin(); return false; }
  $("login").hidden = true;
  return true;
}

$("login-form").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  try {
    await post("/api/login", { name: $("login-name").value, password: $("login-password").value });
    $("login-password").value = "";
    if (await refreshSession()) connect();
  } catch (err) {
    $("login-error").textContent = err.message;
  }
});
$("logout").addEventListener("click", async () => {
  await post("/api/logout", {}).catch(() => {});
  await refreshSession();
});

// -- the stream -----------------------------------------------------------------------------

function setLink(up, text) {
  const b = $("link");
  b.textContent = text;
  b.className = "badge " + (up ? "ok" : "off");
}

function connect() {
  if (S.stream) S.stream.close();
  const es = new EventSource("/api/events");
  S.stream = es;
  es.onopen = () => {  // a (re)connected stream replays the whole log: start the table afresh
    setLink(true, "live");
    $("log").tBodies[0].textContent = "";
  };
  es.onerror = () => {
    setLink(false, "disconnected – retrying");
    refreshSession().catch(() => {});
  };
  es.addEventListener("session", (e) => { const s = JSON.parse(e.data); $("title").textContent = s.title; });
  es.addEventListener("devices", (e) => { renderDevices(JSON.parse(e.data)); window.dashboard.deviceUpdates++; });
  es.addEventListener("tree", (e) => {
    window.dashboard.treeArrivedAt = performance.timeOrigin + performance.now();  // the benchmark's baseline
    renderTree(JSON.parse(e.data));
    window.dashboard.treeUpdates++;
  });
  es.addEventListener("log", (e) => renderLog(JSON.parse(e.data)));
  es.addEventListener("expired", () => { es.close(); S.stream = null; showLogin("your session has expired; log in again"); });
}

// -- the tree -------------------------------------------------------------------------------

const MARKS = { SUCCESS: "✓", FAILURE: "✗", RUNNING: "~", IDLE: " " };

function flatten(root) {
  const out = [];
  const walk = (n, parent, depth) => {
    const item = { n, parent, depth };
    out.push(item);
    for (const c of n.children || []) walk(c, item, depth + 1);
  };
  if (root) walk(root, null, 0);
  return out;
}

function buildTree(items) {
  const box = $("tree");
  box.textContent = "";
  S.treeEls = [];
  const lists = new Map();
  const top = el("ul");
  box.append(top);
  for (const item of items) {
    const row = el("div", { class: "node" },
      el("span", { class: "mark" }), el("span", { class: "name" }), el("span", { class: "type" }),
      el("span", { class: "reason" }));
    const li = el("li", {}, row);
    const parentList = item.parent ? lists.get(item.parent) : top;
    parentList.append(li);
    if ((item.n.children || []).length) {
      const ul = el("ul");
      li.append(ul);
      lists.set(item, ul);
    }
    S.treeEls.push(row);
  }
}

function renderTree(t) {
  $("tree-name").textContent = t.name ? `– ${t.name}` : "";
  const ts = $("tree-status");
  ts.textContent = t.status ? `task ${t.status.toLowerCase()}` : "no task";
  ts.className = "badge " + ({ SUCCESS: "ok", FAILURE: "bad", RUNNING: "run" }[t.status] || "");
  if (!t.root) { $("tree").innerHTML = '<p class="muted">no tree running yet</p>'; S.treeKey = ""; return; }
  const items = flatten(t.root);
  const key = items.map((i) => `${i.depth}:${i.n.name}:${i.n.type}`).join("|");
  if (key !== S.treeKey) { buildTree(items); S.treeKey = key; }
  items.forEach((item, i) => {
    const n = item.n;
    item.path = n.status === "RUNNING" && (item.parent === null || item.parent.path);
    const row = S.treeEls[i];
    const [mark, name, type, reason] = row.children;
    row.dataset.status = n.status;
    row.classList.toggle("path", Boolean(item.path));
    row.classList.toggle("halting", Boolean(n.halting));
    mark.textContent = n.halting ? "h" : MARKS[n.status];
    name.textContent = n.name;
    const kind = n.type === n.name || !(n.children || []).length && ["Action", "Condition"].includes(n.kind) ? "" : n.type;
    type.textContent = kind;
    const why = n.status === "FAILURE" && n.failure_reason ? `– ${n.failure_reason}` : (n.halt_timed_out ? `!! ${n.halt_timed_out}` : "");
    if (reason.textContent !== why) reason.textContent = why;
  });
}

// -- devices and skills ---------------------------------------------------------------------

function deviceKey(d) {
  return JSON.stringify([d.device, d.state.map((v) => v.name), d.conditions.map((c) => c.name), d.methods.map((m) => m.name),
    d.skills.map((s) => [s.name, s.parameters.map((p) => p.name), ["pre", "inv", "post"].map((k) => s[k].map((c) => c.name))])]);
}

function buildDevice(d) {
  const refs = {};
  const card = el("section", { class: "card device", "data-device": d.device });
  const conn = el("span", { class: "badge" });
  refs.conn = conn;
  const ident = Object.entries(d.identification || {}).map(([k, v]) => `${k}: ${v}`).join("\n");
  card.append(el("h2", { title: ident }, d.device, el("span", { class: "endpoint", text: d.endpoint }), conn));
  const state = el("table", {}, el("tr", {}, el("th", { text: "state" }), el("th", { text: "value" })));
  for (const v of d.state) {
    const cell = el("td", { class: "value", "data-var": v.name });
    refs["s:" + v.name] = cell;
    state.append(el("tr", { title: v.description || "" }, el("td", { text: v.name }), cell));
  }
  card.append(state);
  if (d.conditions.length) {
    const conds = el("div", { class: "methods" });
    for (const c of d.conditions) {
      const span = el("span", { class: "cond", title: c.expression, "data-cond": c.name });
      refs["c:" + c.name] = span;
      conds.append(span);
    }
    card.append(conds);
  }
  const plain = d.methods.filter((m) => !m.inputs || m.inputs.length === 0);
  if (plain.length) {
    const box = el("div", { class: "methods" });
    for (const m of plain) {
      box.append(el("button", { type: "button", "data-method": m.name, "data-device": d.device, text: m.name }));
    }
    card.append(box);
  }
  for (const m of d.methods.filter((x) => x.inputs && x.inputs.length)) {  // e.g. Axis.Block(Blocked)
    const form = el("form", { class: "methods method-form", "data-device": d.device, "data-form-method": m.name });
    for (const name of m.inputs) form.append(el("input", { name, placeholder: name, size: 8, "aria-label": name }));
    form.append(el("button", { type: "submit", "data-form-method": m.name, text: m.name }));
    card.append(form);
  }
  for (const s of d.skills) {
    const q = `${d.device}.${s.name}`;
    const badge = el("span", { class: "badge", "data-skill-state": q });
    refs["k:" + s.name] = badge;
    const head = el("div", { class: "head" }, el("span", { class: "name", text: s.name, title: s.description || "" }), badge);
    for (const cmd of ["Reset", "Halt"]) {
      head.append(el("button", { type: "button", "data-command": cmd, "data-skill": q, text: cmd }));
    }
    const detail = el("div", { class: "detail" });
    for (const p of s.parameters) {
      const span = el("span", { "data-param": `${q}.${p.name}` });
      refs[`p:${s.name}.${p.name}`] = span;
      detail.append(span);
    }
    for (const kind of ["pre", "inv", "post"]) {
      for (const c of s[kind]) {
        const span = el("span", { class: "cond", title: c.expression });
        refs[`q:${s.name}.${kind}.${c.name}`] = span;
        detail.append(span);
      }
    }
    const why = el("div", { class: "detail why", "data-why": q });
    refs["w:" + s.name] = why;
    card.append(el("div", { class: "skill", "data-skill": q }, head, detail, why));
  }
  return { card, refs };
}

function stateClass(label) {
  if (!label) return "";
  if (["Completed", "Idle"].includes(label)) return label === "Completed" ? "ok" : "";
  if (["Stopped", "Aborted", "Stopping", "Aborting"].includes(label)) return "bad";
  return "run";
}

function setText(e, text) { if (e.textContent !== text) e.textContent = text; }

function condText(e, name, value) {
  setText(e, `${value === true ? "✓" : value === false ? "✗" : "?"} ${name}`);
  e.className = "cond " + (value === true ? "true" : value === false ? "false" : "");
}

function renderDevices(devices) {
  S.devices = devices;
  const box = $("devices");
  if (!devices.length) return;
  if (box.querySelector("p.muted")) box.textContent = "";
  const seen = new Set();
  for (const d of devices) {
    seen.add(d.device);
    const key = deviceKey(d);
    let entry = S.deviceKeys.get(d.device);
    if (!entry || entry.key !== key) {
      const built = buildDevice(d);
      if (entry) entry.card.replaceWith(built.card); else box.append(built.card);
      entry = { key, ...built };
      S.deviceKeys.set(d.device, entry);
      applyRights();
    }
    const r = entry.refs;
    setText(r.conn, d.connected ? "connected" : "disconnected");
    r.conn.className = "badge " + (d.connected ? "ok" : "off");
    for (const v of d.state) setText(r["s:" + v.name], fmt(v.value) + (v.unit ? ` ${v.unit}` : ""));
    for (const c of d.conditions) condText(r["c:" + c.name], c.name, c.value);
    for (const s of d.skills) {
      const b = r["k:" + s.name];
      setText(b, s.state || "unknown");
      b.className = "badge " + stateClass(s.state);
      for (const p of s.parameters) {
        const range = p.range ? ` [${fmt(p.range[0])}…${fmt(p.range[1])}]` : "";
        setText(r[`p:${s.name}.${p.name}`], `${p.name} = ${fmt(p.value)}${p.unit ? " " + p.unit : ""}${range}`);
      }
      for (const kind of ["pre", "inv", "post"]) {
        for (const c of s[kind]) condText(r[`q:${s.name}.${kind}.${c.name}`], `${kind} ${c.name}`, c.value);
      }
      const why = [s.failure_reason && `failure: ${s.failure_reason}`, s.last_refusal && `last refusal: ${s.last_refusal}`];
      setText(r["w:" + s.name], why.filter(Boolean).join(" · "));
    }
  }
  for (const [name, entry] of S.deviceKeys) {
    if (!seen.has(name)) { entry.card.remove(); S.deviceKeys.delete(name); }
  }
  renderSafety(devices);
  renderRequest(devices);
}

function renderSafety(devices) {
  const safety = devices.find((d) => d.methods.some((m) => m.name === "TriggerEmergencyStop"));
  for (const id of ["estop", "release", "ack"]) $(id).hidden = !safety;
  const badge = $("safety-state");
  if (!safety) { badge.hidden = true; return; }
  badge.hidden = false;
  const value = (name) => (safety.state.find((v) => v.name === name) || {}).value;
  const ok = (safety.conditions.find((c) => c.name === "SafetyOk") || {}).value;
  const text = value("EmergencyStop") ? "EMERGENCY STOP pressed" : value("Acknowledged") === false ? "released – acknowledge" : ok === false ? "safety not ok" : "safety ok";
  setText(badge, text);
  badge.className = "badge " + (value("EmergencyStop") || ok === false ? "bad" : "ok");
  for (const id of ["estop", "release", "ack"]) $(id).dataset.device = safety.device;
}

function renderRequest(devices) {
  const panel = devices.find((d) => d.panel && d.panel.waiting);
  const box = $("request");
  if (!panel) {
    if (!box.hidden) { box.hidden = true; $("req-error").textContent = ""; $("req-value").value = ""; }
    return;
  }
  const p = panel.panel;
  const wasHidden = box.hidden;
  box.hidden = false;
  box.dataset.device = panel.device;
  setText($("req-device"), `– ${panel.device}`);
  setText($("req-prompt"), p.request || "The operator is asked for a value");
  setText($("req-unit"), p.unit || "");
  setText($("req-range"), p.range ? `allowed ${fmt(p.range[0])} to ${fmt(p.range[1])}${p.unit ? " " + p.unit : ""}` : "");
  if (wasHidden) $("req-value").focus();
}

$("req-form").addEventListener("submit", async (ev) => {
  ev.preventDefault();
  const device = $("request").dataset.device;
  const text = $("req-value").value.trim();
  const value = Number(text);
  $("req-error").textContent = "";
  if (text === "" || !Number.isFinite(value)) { $("req-error").textContent = "enter a number"; return; }
  try {
    await post("/api/answer", { device, value });
    toast(`answered ${value}`);
  } catch (err) {
    $("req-error").textContent = `refused: ${err.message}`;
  }
});
$("req-cancel").addEventListener("click", () => {
  act("/api/call", { device: $("request").dataset.device, method: "Cancel" }, "request declined").catch(() => {});
});

document.addEventListener("click", (ev) => {
  const b = ev.target.closest("button[data-method], button[data-command]");
  if (!b || b.disabled || !b.dataset.device && !b.dataset.skill) return;
  if (b.dataset.method) {
    act("/api/call", { device: b.dataset.device, method: b.dataset.method }, `${b.dataset.device}.${b.dataset.method}`).catch(() => {});
  } else {
    act("/api/skill", { skill: b.dataset.skill, command: b.dataset.command }, `${b.dataset.skill}.${b.dataset.command}`).catch(() => {});
  }
});

function parseArg(text) {  // true/false, a number, else the text; the server checks the types
  const t = text.trim();
  if (t === "true" || t === "false") return t === "true";
  if (t !== "" && Number.isFinite(Number(t))) return Number(t);
  return t;
}

document.addEventListener("submit", (ev) => {
  const form = ev.target.closest("form[data-form-method]");
  if (!form) return;
  ev.preventDefault();
  const args = [...form.querySelectorAll("input")].map((i) => parseArg(i.value));
  const { device, formMethod } = form.dataset;
  act("/api/call", { device, method: formMethod, args }, `${device}.${formMethod}(${args.join(", ")})`).catch(() => {});
});

// -- the event log --------------------------------------------------------------------------

function renderLog(entries) {
  const body = $("log").tBodies[0];
  for (const e of entries) {
    const t = new Date(e.t * 1000);
    const time = t.toLocaleTimeString([], { hour12: false }) + "." + String(t.getMilliseconds()).padStart(3, "0");
    body.prepend(el("tr", { class: e.kind }, el("td", { text: time }), el("td", { text: e.kind }),
      el("td", { text: e.source }), el("td", { text: e.text }), el("td", { text: e.user || "" })));
    window.dashboard.logEntries++;
  }
  while (body.rows.length > 400) body.deleteRow(body.rows.length - 1);
}

// -- start ----------------------------------------------------------------------------------

refreshSession().then((ok) => { if (ok) connect(); }).catch((err) => setLink(false, `no server: ${err.message}`));
