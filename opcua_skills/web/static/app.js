// opcua-skills dashboard: the live tree, devices, skills, event log and operator panel.
// Plain JavaScript, no libraries, no build step. The server pushes "session", "devices",
// "tree" and "log" as server-sent events (/api/events); actions are JSON POSTs (/api/...).
"use strict";

const $ = (id) => document.getElementById(id);
const S = { session: null, devices: [], canAct: false, rank: 0, stream: null, treeKey: "", treeEls: new Map(), deviceKeys: new Map(),
  tree: null, alarms: [], open: new Map(), pictureKey: "", followKey: "", fit: null, task: null };
window.dashboard = { treeUpdates: 0, treeMs: 0, deviceUpdates: 0, logEntries: 0, pictureFrames: 0 };  // for tests and the benchmark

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

const RANK = { OBSERVER: 1, OPERATOR: 2, ENGINEER: 3, ADMIN: 4 };

function setSession(s) {
  S.session = s;
  S.canAct = Boolean(s.can_act);
  S.rank = s.user ? RANK[s.role] || 0 : 0;
  $("title").textContent = s.title || "opcua-skills";
  document.title = `${s.title || "opcua-skills"} – dashboard`;
  $("who").textContent = s.secure ? (s.user ? `${s.user} (${(s.role || "").toLowerCase()})` : "") : "open mode (local)";
  $("logout").hidden = !(s.secure && s.user);
  setView(localStorage.getItem(viewKey()) || (S.rank >= RANK.ENGINEER ? "engineering" : "operator"));
  applyRights();
}

// -- the two views, kept per user in the browser --------------------------------------------

function viewKey() { return `opcua-skills.view.${S.session && S.session.user || ""}`; }

function setView(view) {
  document.body.dataset.view = view;
  $("view").textContent = view === "operator" ? "engineering view" : "operator view";
  S.treeKey = ""; S.followKey = "";  // the tree panel's width changed: lay it out again
  if (S.tree) renderTree(S.tree);
}

$("view").addEventListener("click", () => {
  const view = document.body.dataset.view === "operator" ? "engineering" : "operator";
  localStorage.setItem(viewKey(), view);
  setView(view);
});

// A button's data-role is the lowest role that may press it (the server says so for device
// methods, and checks again); data-blocked says the state does not allow it now.
function applyRights() {
  document.body.dataset.canAct = S.canAct ? "yes" : "no";
  for (const b of document.querySelectorAll("button[data-role]")) {
    const need = RANK[(b.dataset.role || "operator").toUpperCase()] || RANK.OPERATOR;
    const may = S.rank >= need;
    b.disabled = !may || b.dataset.blocked === "yes";
    b.title = may ? (b.dataset.why || "") : `needs an ${b.dataset.role}`;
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
    const t0 = performance.now();
    window.dashboard.treeArrivedAt = performance.timeOrigin + t0;  // the benchmark's baseline
    renderTree(JSON.parse(e.data));
    window.dashboard.treeUpdates++;
    window.dashboard.treeMs += performance.now() - t0;  // the page's own time per update (bench: tree_render_ms)
  });
  es.addEventListener("task", (e) => renderTask(JSON.parse(e.data)));
  es.addEventListener("alarms", (e) => renderAlarms(JSON.parse(e.data)));
  es.addEventListener("picture", (e) => renderFrame(JSON.parse(e.data)));
  es.addEventListener("log", (e) => renderLog(JSON.parse(e.data)));
  es.addEventListener("expired", () => { es.close(); S.stream = null; showLogin("your session has expired; log in again"); });
}

// -- the tree: a graph (left to right, Groot-like), drawn as SVG here ------------------------
// Shown status: red (FAILURE) only for the failure that ended the task; a false condition
// under a running step is "BLOCKED" (amber: what the step is working on), under a finished
// one "FALSE" (neutral); whatever hangs under an idle or finished-and-left node is "IDLE".
// A subtree is open when the person opened it, else when it is one of the top two levels, on
// the running or failed path, or small (a bigger finished or idle subtree is collapsed). The SVG is the
// accessible view too: a tree of treeitems, focusable, Enter or Space opens and closes.

const MARKS = { SUCCESS: "✓", FAILURE: "✗", RUNNING: "~", IDLE: " ", BLOCKED: "…", FALSE: "·", WAITING: "‖" };
const SAYS = { SUCCESS: "done", FAILURE: "failed", RUNNING: "running", IDLE: "not active", BLOCKED: "not yet, being worked on",
  FALSE: "not true", WAITING: "waiting" };
const WRAPPERS = { Run: "steps", Guarded: "while keeping", Inv: "keeping" };
const KINDS = { Sequence: "one after another", GoalSequence: "one after another", SequenceWithMemory: "one after another",
  ReactiveSequence: "all of them, rechecked", Fallback: "the first that works", ReactiveFallback: "done if it holds, else",
  Parallel: "at the same time", Refinement: "holds, or is achieved", PlanRoot: "the task" };
const G = { H: 34, DX: 18, DY: 8, MIN: 64, MAX: 190, PAD: 26, SMALL: 3, FIT: 1.25 };
const SVGNS = "http://www.w3.org/2000/svg";

function svg(tag, attrs, text) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs || {})) if (v !== undefined && v !== null) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}

function flatten(root) {
  const out = [];
  const walk = (n, parent, depth, key) => {
    const item = { n, parent, depth, key, kids: [], size: 0 };
    out.push(item);
    if (parent) parent.kids.push(item);
    (n.children || []).forEach((c, i) => walk(c, item, depth + 1, `${key}/${i}:${c.name}`));
    if (parent) parent.size += item.size + 1;
  };
  if (root) walk(root, null, 0, root.name);
  return out;
}

function shownStatus(item) {
  const n = item.n, p = item.parent;
  if (p && p.shown === "IDLE") return "IDLE";
  if (n.waiting_for && n.status === "RUNNING") return "WAITING";
  if (n.status === "FAILURE") {
    if (!p || p.shown === "FAILURE") return "FAILURE";
    return p.shown === "RUNNING" || p.shown === "WAITING" ? "BLOCKED" : "FALSE";
  }
  if (n.status === "SKIPPED") return "IDLE";
  if (p && p.shown === "SUCCESS" && n.status === "IDLE") return "IDLE";
  return n.status;
}

function labels() {  // names a person reads: skills' and conditions' descriptions
  const skills = new Map(), preds = new Map();
  for (const d of S.devices) {
    for (const s of d.skills) skills.set(`${d.device}.${s.name}`, s.description || "");
    for (const c of d.conditions) if (c.predicate && !preds.get(c.predicate)) preds.set(c.predicate, c.description || "");
  }
  return { skills, preds };
}

function nodeLabel(n, L) {
  if (n.waiting_for) return `waiting for: ${n.waiting_for}`;
  if (n.type === "Refinement") return `ensure: ${L.preds.get(n.name) || n.name}`;
  const dot = n.name.lastIndexOf(".");
  const tail = n.name.slice(dot + 1);
  if (WRAPPERS[tail] && L.skills.has(n.name.slice(0, dot))) return WRAPPERS[tail];
  if (L.skills.has(n.name)) return L.skills.get(n.name) || n.name;
  if (L.preds.has(n.name) && !(n.children || []).length) return `${L.preds.get(n.name) || n.name}?`;
  return n.name;
}

function subLine(item, L) {  // the second line: why it failed or waits, else what kind of step it is
  const n = item.n;
  if (item.shown === "FAILURE" && n.failure_reason) return n.failure_reason;
  if (n.halt_timed_out) return `halt: ${n.halt_timed_out}`;
  if (n.halting) return "halting…";
  if (item.kids.length && !item.open) return `${item.size} more inside`;
  if (L.skills.has(n.name)) return `skill ${n.name}`;
  if (n.kind === "Condition") return item.shown === "BLOCKED" ? "not yet: being worked on" : "condition";
  return KINDS[n.type] || n.kind.toLowerCase();
}

function openByDefault(item) {
  return item.depth < 2 || Boolean(item.path) || item.shown === "FAILURE" || item.size <= G.SMALL;
}

const measure = (() => {  // text widths for the boxes, from a canvas (no layout pass), remembered
  const ctx = document.createElement("canvas").getContext("2d"), seen = new Map();
  return (text, font) => {
    const key = font + "|" + text;
    let w = seen.get(key);
    if (w === undefined) {
      ctx.font = font;
      w = ctx.measureText(text).width;
      if (seen.size > 5000) seen.clear();
      seen.set(key, w);
    }
    return w;
  };
})();
const FONT = { name: "600 12px system-ui, sans-serif", sub: "11px system-ui, sans-serif" };

const FITTED = new Map();

function fit(text, font, width) {  // the text, shortened with "…" to fit width (remembered: labels repeat)
  const key = `${font}|${width}|${text}`;
  let out = FITTED.get(key);
  if (out === undefined) {
    out = text;
    if (measure(text, font) > width) {
      let lo = 0, hi = text.length;
      while (lo < hi) { const mid = (lo + hi + 1) >> 1; if (measure(text.slice(0, mid) + "…", font) <= width) lo = mid; else hi = mid - 1; }
      out = text.slice(0, lo) + "…";
    }
    if (FITTED.size > 5000) FITTED.clear();
    FITTED.set(key, out);
  }
  return out;
}

function layout(items) {  // visible nodes in pre-order, x by depth (columns as wide as their labels), y by leaf rows
  const vis = [], widths = [];
  let row = 0;
  const place = (item) => {
    vis.push(item);
    const want = Math.max(measure(item.label, FONT.name), Math.min(measure(item.sub, FONT.sub), 150)) + G.PAD + 16;
    widths[item.depth] = Math.max(widths[item.depth] || G.MIN, Math.min(G.MAX, want));
    const kids = item.open ? item.kids : [];
    kids.forEach(place);
    item.y = kids.length ? (kids[0].y + kids[kids.length - 1].y) / 2 : row++ * (G.H + G.DY);
  };
  place(items[0]);
  const xs = [0];
  widths.forEach((w, d) => { xs[d + 1] = xs[d] + w + G.DX; });
  for (const item of vis) { item.x = xs[item.depth]; item.w = widths[item.depth]; }
  return { vis, width: xs[widths.length] - G.DX + 4, height: row * (G.H + G.DY) - G.DY + 4 };
}

function drawTree(box, shape) {
  const root = svg("svg", { width: shape.width, height: shape.height, viewBox: `-2 -2 ${shape.width} ${shape.height}`,
    role: "tree", "aria-label": "behavior tree" });
  const edges = svg("g", { class: "edges" }), nodes = svg("g", { class: "nodes" });
  root.append(edges, nodes);
  S.treeEls = new Map();
  for (const item of shape.vis) {
    const p = item.parent;
    let edge = null;
    if (p) {
      const x1 = p.x + p.w, y1 = p.y + G.H / 2, x2 = item.x, y2 = item.y + G.H / 2, mx = (x1 + x2) / 2;
      edge = svg("path", { class: "edge", d: `M${x1},${y1} C${mx},${y1} ${mx},${y2} ${x2},${y2}` });
      edges.append(edge);
    }
    const parent = item.kids.length > 0;
    const g = svg("g", { class: parent ? "node parent" : "node", transform: `translate(${item.x},${item.y})`,
      "data-key": item.key, "data-name": item.n.name, "data-kind": item.n.kind, "data-open": parent ? String(item.open) : null,
      role: "treeitem", "aria-level": item.depth + 1, "aria-expanded": parent ? String(item.open) : null,
      tabindex: parent ? 0 : -1 });
    const title = svg("title");
    g.append(title, svg("rect", { class: "box", width: item.w, height: G.H, rx: 5 }),
      svg("text", { class: "mark", x: 13, y: 15, "text-anchor": "middle" }),
      svg("text", { class: "name", x: 24, y: 14 }), svg("text", { class: "sub", x: 24, y: 28 }));
    if (parent) g.append(svg("text", { class: "fold", x: item.w - 9, y: 21, "text-anchor": "middle" }, item.open ? "−" : "+"));
    nodes.append(g);
    const [, , mark, name, sub] = g.children;
    S.treeEls.set(item.key, { g, title, mark, name, sub, edge });
  }
  box.replaceChildren(root);
}

function paintNode(item) {
  const e = S.treeEls.get(item.key), n = item.n, g = e.g;
  g.dataset.status = n.status;
  g.dataset.shown = item.shown;
  g.dataset.reason = n.failure_reason || "";
  g.dataset.auto = String(item.auto);
  g.classList.toggle("path", Boolean(item.path));
  g.classList.toggle("halting", Boolean(n.halting));
  if (e.edge) e.edge.classList.toggle("path", Boolean(item.path));
  setText(e.mark, n.halting ? "h" : MARKS[item.shown] || " ");
  setText(e.name, fit(item.label, FONT.name, item.w - G.PAD - (item.kids.length ? 12 : 0)));
  setText(e.sub, fit(item.sub, FONT.sub, item.w - G.PAD - (item.kids.length ? 12 : 0)));
  const kind = `${n.type}${n.kind && n.kind !== n.type ? ", " + n.kind : ""}`;
  setText(e.title, `${item.label}\n${n.name} (${kind}): ${SAYS[item.shown] || item.shown}` +
    (n.failure_reason ? `\n${n.failure_reason}` : ""));
  g.setAttribute("aria-label", `${item.label}: ${SAYS[item.shown] || item.shown}`);
}

function renderTree(t) {
  S.tree = t;
  $("tree-name").textContent = t.name ? `– ${t.name}` : "";
  const ts = $("tree-status");
  ts.hidden = !t.status;
  ts.textContent = t.status ? `task ${t.status.toLowerCase()}` : "";
  ts.className = "badge " + ({ SUCCESS: "ok", FAILURE: "bad", RUNNING: "run" }[t.status] || "");
  renderNow();
  const box = $("tree");
  if (!t.root) { box.innerHTML = '<p class="muted">no task</p>'; S.treeKey = ""; return; }
  const items = flatten(t.root), L = labels();
  for (const item of items) {
    item.shown = shownStatus(item);
    item.path = ["RUNNING", "WAITING"].includes(item.shown) && (item.parent === null || item.parent.path);
  }
  for (const item of items) {
    item.auto = openByDefault(item);
    item.open = item.kids.length > 0 && (S.open.has(item.key) ? S.open.get(item.key) : item.auto);
    item.label = nodeLabel(item.n, L);
    item.sub = subLine(item, L);
  }
  const shape = layout(items);
  const key = shape.vis.map((i) => `${i.key}${i.open ? "+" : "-"}${i.label}`).join("|") + shape.width;
  if (key !== S.treeKey) {
    drawTree(box, shape);
    S.treeKey = key;
    const fitted = S.fit === null ? shape.width <= box.clientWidth * G.FIT : S.fit;  // small enough: all of it at once
    box.classList.toggle("fit", fitted);
    setText($("tree-fit"), fitted ? "actual size" : "fit");
  }
  shape.vis.forEach(paintNode);
  follow(box, shape.vis);
}

function follow(box, vis) {  // keep the running step in sight when it changes (the person may pan meanwhile)
  const now = vis.filter((i) => i.path && !(i.open && i.kids.length)).pop();
  if (!now || now.key === S.followKey || box.classList.contains("fit")) return;
  S.followKey = now.key;
  const right = now.x + now.w + 12, bottom = now.y + G.H + 12;
  if (right > box.scrollLeft + box.clientWidth || now.x < box.scrollLeft) box.scrollLeft = Math.max(0, right - box.clientWidth);
  if (bottom > box.scrollTop + box.clientHeight || now.y < box.scrollTop) box.scrollTop = Math.max(0, bottom - box.clientHeight);
}

function toggleNode(g) {  // the person's choice; back to the default when it agrees with it
  const open = g.dataset.open !== "true";
  if (String(open) === g.dataset.auto) S.open.delete(g.dataset.key); else S.open.set(g.dataset.key, open);
  if (S.tree) renderTree(S.tree);
  const again = [...$("tree").querySelectorAll(".node")].find((x) => x.dataset.key === g.dataset.key);
  if (again) again.focus();
}

$("tree").addEventListener("click", (ev) => {
  const g = ev.target.closest(".node.parent");
  if (g && !S.dragged) toggleNode(g);
});
$("tree").addEventListener("keydown", (ev) => {
  const g = ev.target.closest(".node.parent");
  if (g && (ev.key === "Enter" || ev.key === " ")) { ev.preventDefault(); toggleNode(g); }
});
$("tree").addEventListener("pointerdown", (ev) => {  // drag to pan
  if (ev.button !== 0) return;
  const box = $("tree"), start = { x: ev.clientX, y: ev.clientY, left: box.scrollLeft, top: box.scrollTop };
  S.dragged = false;
  const move = (e) => {
    if (Math.abs(e.clientX - start.x) + Math.abs(e.clientY - start.y) > 4) S.dragged = true;
    box.scrollLeft = start.left - (e.clientX - start.x);
    box.scrollTop = start.top - (e.clientY - start.y);
  };
  const up = () => { window.removeEventListener("pointermove", move); window.removeEventListener("pointerup", up); };
  window.addEventListener("pointermove", move);
  window.addEventListener("pointerup", up);
});

let resizing = 0;
window.addEventListener("resize", () => {  // fit or actual size follows the panel's width
  clearTimeout(resizing);
  resizing = setTimeout(() => { S.treeKey = ""; S.followKey = ""; if (S.tree) renderTree(S.tree); }, 150);
});

$("tree-all").addEventListener("click", () => {
  const open = $("tree-all").textContent === "expand all";
  for (const item of flatten(S.tree && S.tree.root)) if (item.kids.length) S.open.set(item.key, open || item.parent === null);
  $("tree-all").textContent = open ? "collapse all" : "expand all";
  if (S.tree) renderTree(S.tree);
});
$("tree-fit").addEventListener("click", () => {  // from now on the person's choice
  S.fit = $("tree").classList.toggle("fit");
  $("tree-fit").textContent = S.fit ? "actual size" : "fit";
  S.followKey = "";
  if (S.tree) renderTree(S.tree);
});

// -- the task: "now: ..." in a person's words, and the restart an Operator may ask for -------

function renderNow() {
  const t = S.tree, task = S.task, now = $("now");
  let text = "no task", cls = "now muted";
  if (t && t.root) {
    const items = flatten(t.root);
    const waiting = items.find((i) => i.n.waiting_for && i.n.status === "RUNNING");
    const panel = S.devices.find((d) => d.panel && d.panel.waiting);
    const running = items.filter((i) => i.n.status === "RUNNING" && !(i.n.children || []).length);
    const ended = task && !task.running && task.last && !task.last.ok ? task.last : null;
    if (task && task.running && task.stopping) { text = `now: stopping the task (asked by ${task.stopped_by})`; cls = "now wait"; }
    else if (t.status === "SUCCESS") { text = `done: the task succeeded at ${clock(t.changed_at)}`; cls = "now ok"; }
    else if (t.status === "FAILURE") {  // the runner's words when it has them (they may say more than the tree's)
      text = `failed at ${clock(t.changed_at)}: ${ended && ended.text || t.root.failure_reason || "see the tree"}`; cls = "now bad";
    }
    else if (waiting) { text = `now: waiting for: ${waiting.n.waiting_for}`; cls = "now wait"; }
    else if (panel) { text = `now: waiting for the operator: ${panel.panel.request || "a value"}`; cls = "now wait"; }
    else if (running.length) { text = "now: " + running.map((i) => doing(i.n)).join("; "); cls = "now run"; }
    else if (t.status === "RUNNING") { text = "now: checking"; cls = "now run"; }
    else if (ended) { text = `ended at ${clock(ended.t)}: ${ended.text}`; cls = "now bad"; }  // halted, e.g. timed out
    else if (t.status === "IDLE") text = "task not started";
  }
  setText(now, text);
  now.className = cls;
}

function renderTask(task) {
  S.task = task;
  const b = $("task-restart"), stop = $("task-stop");
  b.hidden = stop.hidden = !task;
  if (task) {
    stop.dataset.blocked = task.running && !task.stopping ? "no" : "yes";
    stop.dataset.why = task.running ? (task.stopping ? `stopping (asked by ${task.stopped_by})` : "") : "the task is not running";
    setText(b, task.last && task.last.ok ? "Run the task again" : "Restart task");
    b.dataset.blocked = task.can_restart ? "no" : "yes";
    b.dataset.why = task.can_restart ? "runs the task again from the current state: what already holds is not redone"
      : task.running ? "the task is running" : "the runner offers no restart now";
    setText($("task-runs"), task.runs > 1 ? `run ${task.runs}${task.restarted_by ? `, restarted by ${task.restarted_by}` : ""}` : "");
    applyRights();
  }
  renderNow();
}

$("task-restart").addEventListener("click", () => {
  act("/api/task", { command: "restart" }, "task restarted").catch(() => {});
});
$("task-stop").addEventListener("click", () => {
  act("/api/task", { command: "stop" }, "task stopped").catch(() => {});
});

function doing(n) {
  const L = labels();
  const dot = n.name.lastIndexOf(".");
  const dev = S.devices.find((d) => d.device === n.name.slice(0, dot));
  const skill = dev && dev.skills.find((s) => s.name === n.name.slice(dot + 1));
  if (!skill) return nodeLabel(n, L);
  const params = skill.parameters.map((p) => `${p.name} ${fmt(p.value)}${p.unit ? " " + p.unit : ""}`).join(", ");
  return `${skill.description || n.name} (${n.name}${params ? ": " + params : ""})`;
}

function clock(t) {
  return t ? new Date(t * 1000).toLocaleTimeString([], { hour12: false }) : "";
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
      box.append(el("button", { type: "button", "data-method": m.name, "data-device": d.device, "data-role": m.role, text: m.name }));
    }
    card.append(box);
  }
  for (const m of d.methods.filter((x) => x.inputs && x.inputs.length)) {  // e.g. Axis.Block(Blocked)
    const form = el("form", { class: "methods method-form", "data-device": d.device, "data-form-method": m.name });
    for (const name of m.inputs) form.append(el("input", { name, placeholder: name, size: 8, "aria-label": name }));
    form.append(el("button", { type: "submit", "data-form-method": m.name, "data-role": m.role, text: m.name }));
    card.append(form);
  }
  for (const s of d.skills) {
    const q = `${d.device}.${s.name}`;
    const badge = el("span", { class: "badge", "data-skill-state": q });
    refs["k:" + s.name] = badge;
    const head = el("div", { class: "head" }, el("span", { class: "name", text: s.name, title: s.description || "" }), badge);
    for (const cmd of ["Reset", "Halt"]) {
      head.append(el("button", { type: "button", "data-command": cmd, "data-skill": q, "data-role": "operator", text: cmd }));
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
      const failed = ["Stopped", "Aborted"].includes(s.state);  // red only while it matters
      const why = [s.failure_reason && `failure: ${s.failure_reason}`, s.last_refusal && `last refusal: ${s.last_refusal}`];
      setText(r["w:" + s.name], why.filter(Boolean).join(" · "));
      r["w:" + s.name].classList.toggle("bad", failed && Boolean(s.failure_reason));
    }
  }
  for (const [name, entry] of S.deviceKeys) {
    if (!seen.has(name)) { entry.card.remove(); S.deviceKeys.delete(name); }
  }
  renderSafety(devices);
  renderRequest(devices);
  renderPicture(devices);
  renderNow();
}

function renderSafety(devices) {
  const safety = devices.find((d) => d.methods.some((m) => m.name === "TriggerEmergencyStop"));
  for (const id of ["estop", "release", "ack"]) $(id).hidden = !safety;
  const badge = $("safety-state");
  if (!safety) { badge.hidden = true; return; }
  badge.hidden = false;
  const value = (name) => (safety.state.find((v) => v.name === name) || {}).value;
  const ok = (safety.conditions.find((c) => c.name === "SafetyOk") || {}).value;
  const pressed = value("EmergencyStop") === true, unacked = value("Acknowledged") === false;
  const text = pressed ? "EMERGENCY STOP pressed" : unacked ? "released – acknowledge" : ok === false ? "safety not ok" : "safety ok";
  setText(badge, text);
  badge.className = "badge " + (pressed || ok === false ? "bad" : "ok");
  for (const id of ["estop", "release", "ack"]) $(id).dataset.device = safety.device;
  $("release").dataset.blocked = pressed ? "no" : "yes";
  $("release").dataset.why = pressed ? "" : "the emergency stop is not pressed";
  $("ack").dataset.blocked = !pressed && unacked ? "no" : "yes";
  $("ack").dataset.why = pressed ? "release the emergency stop first" : unacked ? "" : "nothing to acknowledge";
  applyRights();
}

// -- alarms: the devices' OPC UA alarms, latched until acknowledged ----------------------------
// An alarm needs a person while unacknowledged, or cleared but not confirmed; the banner shows
// the most severe of those (then the latest), its button acknowledges it (and confirms it once cleared).

function renderAlarms(alarms) {
  S.alarms = alarms;
  const open = alarms.filter((a) => a.needs).sort((x, y) => (y.severity || 0) - (x.severity || 0) || y.t - x.t);
  const banner = $("alarm-banner");
  banner.hidden = open.length === 0;
  if (open.length) {
    const a = open[0];
    setText($("alarm-text"), a.text);
    setText($("alarm-time"), `${clock(a.t)}${a.active ? "" : " (cleared)"}`);
    setText($("alarm-more"), open.length > 1 ? `+${open.length - 1} more` : "");
    $("alarm-ack").dataset.alarm = String(a.id);
    setText($("alarm-ack"), a.needs === "confirm" ? "Confirm alarm" : "Acknowledge alarm");
    banner.classList.toggle("cleared", !a.active);
  }
  const body = $("alarms").tBodies[0];
  body.textContent = "";
  if (!alarms.length) body.append(el("tr", {}, el("td", { class: "muted", text: "no alarms" })));
  for (const a of alarms) {
    const state = a.acknowledged_at !== null
      ? `acknowledged by ${a.acknowledged_by} ${clock(a.acknowledged_at)}${a.needs === "confirm" ? ", cleared, not confirmed" : a.active ? ", still active" : ""}`
      : a.active ? "active" : "cleared, not acknowledged";
    body.append(el("tr", { class: a.needs ? (a.active ? "active" : "cleared") : "done", "data-alarm": a.id },
      el("td", { text: clock(a.t) }),
      el("td", {}, el("b", { text: `${a.source} ${a.cause} (${a.severity})` }), " ", a.text,
        el("span", { class: "state", text: state }))));
  }
  applyRights();
}

$("alarm-ack").addEventListener("click", () => {
  act("/api/alarm", { id: Number($("alarm-ack").dataset.alarm) }, "alarm acknowledged").catch(() => {});
});

// -- the picture: the cell rendered by the server (pybullet) from the published state ---------
// The "picture" event says which frame is current and which devices it draws; the page loads
// /api/picture for each new frame, one load at a time (the latest wins). Devices it does not
// draw (no model, or no rendering at all) keep the schematic below.

const RENDER = { frame: 0, covered: [], shows: {}, loading: false, want: 0, last: null };
window.dashboard.renderFrames = 0;

function renderFrame(p) {
  RENDER.last = p;
  const covered = p.available ? p.covered : [];
  RENDER.shows = p.available ? p.shows || {} : {};
  if (covered.join() !== RENDER.covered.join()) { RENDER.covered = covered; S.pictureKey = ""; renderPicture(S.devices); }
  else renderReadout(S.devices);
  const img = $("picture-img");
  img.hidden = !p.available;
  if (!p.available) return;
  RENDER.want = p.frame;
  if (!RENDER.loading && RENDER.want !== RENDER.frame) {
    RENDER.loading = true;
    const frame = RENDER.want;
    img.onload = img.onerror = (ev) => {
      RENDER.loading = false;
      if (ev.type === "load") { RENDER.frame = frame; img.dataset.frame = String(frame); window.dashboard.renderFrames++; }
      renderFrame(RENDER.last);
    };
    img.src = `/api/picture?frame=${frame}`;
  }
}

// -- the schematic of the devices the rendered picture does not draw ---------------------------
// Every device one row: a scalar with a unit is a gauge (its range, else the widest range of
// the device's parameters in that unit, else what has been seen), an angle array (unit rad) a
// planar chain of its joints.

const SCALE = new Map();

// The values the rendered picture draws, in numbers beside it (what an operator reads while
// answering a request for one of them): a row per variable that drives a covered model.
function renderReadout(devices) {
  const rows = [];
  for (const d of devices) {
    const vars = (RENDER.shows[d.device] || []).map((name) => d.state.find((x) => x.name === name)).filter(Boolean);
    if (vars.length) rows.push([d.device, vars]);
  }
  const box = $("picture-values");
  box.hidden = rows.length === 0;
  const key = JSON.stringify(rows.map(([dev, vars]) => [dev, vars.map((v) => v.name)]));
  if (box.dataset.key !== key) {
    box.dataset.key = key;
    box.replaceChildren(...rows.map(([dev, vars]) => el("p", {}, el("b", { text: dev }),
      ...vars.map((v) => el("span", {}, ` ${v.name} `, el("code", { "data-value": `${dev}.${v.name}` }))))));
  }
  for (const [dev, vars] of rows) {
    for (const v of vars) {
      const shown = Array.isArray(v.value) ? v.value.map((x) => (typeof x === "number" ? x.toFixed(2) : fmt(x))).join(" ") : fmt(v.value);
      setText(box.querySelector(`[data-value="${dev}.${v.name}"]`), `${shown}${v.unit ? " " + v.unit : ""}`);
    }
  }
}

function renderPicture(devices) {
  renderReadout(devices);
  const rows = [];
  for (const d of devices) {
    if (RENDER.covered.includes(d.device) || d.panel) continue;  // a panel's values are its request's
    const parts = [], units = new Map();
    for (const s of d.skills) {
      for (const p of s.parameters) {
        if (!p.unit || !p.range) continue;
        const u = units.get(p.unit);
        units.set(p.unit, u ? [Math.min(u[0], p.range[0]), Math.max(u[1], p.range[1])] : [...p.range]);
      }
    }
    for (const v of d.state) {
      v.scale = v.range || units.get(v.unit);
      if (typeof v.value === "number" && v.unit) parts.push({ kind: "gauge", v });
      else if (Array.isArray(v.value) && v.unit === "rad" && v.value.every((x) => typeof x === "number")) parts.push({ kind: "chain", v });
    }
    if (parts.length) rows.push({ d, parts });
  }
  const key = JSON.stringify(rows.map((r) => [r.d.device, r.parts.map((p) => p.v.value)]));
  if (key === S.pictureKey) return;
  S.pictureKey = key;
  const t0 = performance.now();
  window.dashboard.pictureFrames++;
  const W = 420, rowH = 22, chainH = 110;
  let y = 4;
  const svgNS = "http://www.w3.org/2000/svg";
  const svg = document.createElementNS(svgNS, "svg");
  const add = (parent, tag, attrs, text) => {
    const e = document.createElementNS(svgNS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== undefined) e.textContent = text;
    parent.append(e);
    return e;
  };
  for (const r of rows) {
    add(svg, "text", { x: 2, y: y + 14, class: "dev" }, r.d.device);
    y += rowH;
    for (const p of r.parts) {
      const v = p.v;
      if (p.kind === "gauge") {
        const k = `${r.d.device}.${v.name}`;
        const seen = SCALE.get(k) || [0, 0];
        seen[0] = Math.min(seen[0], v.value);
        seen[1] = Math.max(seen[1], v.value);
        SCALE.set(k, seen);
        const [lo, hi] = v.scale || seen;
        const f = hi > lo ? Math.min(1, Math.max(0, (v.value - lo) / (hi - lo))) : 0;
        add(svg, "text", { x: 12, y: y + 12, class: "var" }, v.name);
        add(svg, "rect", { x: 120, y: y + 4, width: 200, height: 10, rx: 3, class: "track" });
        add(svg, "rect", { x: 120 + 200 * f - 3, y: y, width: 6, height: 18, rx: 2, class: "carriage", "data-var": `${r.d.device}.${v.name}` });
        add(svg, "text", { x: 328, y: y + 12, class: "val" }, `${fmt(v.value)} ${v.unit}`);
        y += rowH;
      } else {
        const n = v.value.length, len = (chainH - 10) / Math.max(n, 1);
        let x0 = 200, y0 = y + chainH - 4, a = -Math.PI / 2;
        const pts = [[x0, y0]];
        v.value.forEach((q) => { a += q; x0 += len * Math.cos(a); y0 += len * Math.sin(a); pts.push([x0, y0]); });
        add(svg, "text", { x: 12, y: y + 12, class: "var" }, v.name);
        add(svg, "line", { x1: 150, y1: y + chainH - 4, x2: 250, y2: y + chainH - 4, class: "floor" });
        add(svg, "polyline", { points: pts.map((pt) => pt.map((c) => c.toFixed(1)).join(",")).join(" "), class: "chain",
          "data-var": `${r.d.device}.${v.name}` });
        for (const pt of pts) add(svg, "circle", { cx: pt[0].toFixed(1), cy: pt[1].toFixed(1), r: 3, class: "joint" });
        y += chainH;
      }
    }
  }
  svg.setAttribute("viewBox", `0 0 ${W} ${y + 4}`);
  svg.setAttribute("role", "img");
  svg.setAttribute("aria-label", "schematic of the cell from the devices' published state");
  if (rows.length) $("picture-schematic").replaceChildren(svg); else $("picture-schematic").replaceChildren();
  window.dashboard.pictureMs = (window.dashboard.pictureMs || 0) + performance.now() - t0;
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
    act("/api/call", { device: b.dataset.device, method: b.dataset.method },
      b.dataset.done || `${b.dataset.device}.${b.dataset.method}`).catch(() => {});  // the header's buttons say what they did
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
