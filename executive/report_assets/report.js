// The run report's behaviour (executive/report_html.py inlines this file).
// Everything it shows comes from the JSON in <script id="run-data">: no
// request leaves the page.
"use strict";

const DATA = JSON.parse(document.getElementById("run-data").textContent);
const STATUS = DATA.status_names; // index -> INVALID, RUNNING, SUCCESS, FAILURE
const MARK = { INVALID: "-", RUNNING: "*", SUCCESS: "\u2713", FAILURE: "\u2715" };
const SVG_NS = "http://www.w3.org/2000/svg";
const PAGE = 300; // table rows shown at once; "show more" adds as many

function el(tag, attrs, text) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  return node;
}

function svg(tag, attrs, text) {
  const node = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  return node;
}

// Numbers as `inspect` prints them: floats with one decimal, "inf" kept.
const FLOAT_KEYS = new Set(["t", "t_start", "t_end", "e_t_r", "e_t_h", "cost", "benefit",
  "switch_wait", "switch_in", "re_engage", "t_queued", "t_granted"]);
function fmt(key, value, digits) {
  if (value === null || value === undefined) return "-";
  if (typeof value === "number" && digits !== undefined) return value.toFixed(digits);
  if (typeof value === "number" && FLOAT_KEYS.has(key)) return value.toFixed(1);
  return String(value);
}

// A value of a detail panel: numbers to six significant digits (a float's
// last bits, 27.999999999999996, are no one's business), an object (the
// lookahead's terms) as a table of its own.
function detailValue(value) {
  if (value === null || value === undefined) return document.createTextNode("null");
  if (typeof value === "number") {
    return document.createTextNode(Number.isInteger(value) ? String(value)
      : String(Number(value.toPrecision(6))));
  }
  if (typeof value === "object") {
    const table = el("table", { class: "detail nested" });
    for (const [key, inner] of Object.entries(value)) {
      const tr = el("tr");
      tr.appendChild(el("td", {}, key));
      const td = el("td");
      td.appendChild(detailValue(inner));
      tr.appendChild(td);
      table.appendChild(tr);
    }
    return table;
  }
  return document.createTextNode(String(value));
}

// -- the tree's state at a time: the same rule as `inspect --at` -----------
// A node's status at t is the last status event at or before t, reading the
// log in order and stopping at the first event later than t. With the
// running maximum of the events' times, that prefix is found by bisection;
// snapshots every SNAPSHOT events keep a long log's scrubbing cheap.
const Tree = (() => {
  const nodes = DATA.nodes;
  const index = new Map(nodes.map((n, i) => [n.id, i]));
  const st = DATA.status_events; // {t: [...], node: [...], to: [...]}
  const count = st.t.length;
  const SNAPSHOT = 1024;
  const reach = new Float64Array(count);
  let most = -Infinity;
  for (let i = 0; i < count; i++) { most = Math.max(most, st.t[i]); reach[i] = most; }
  const size = DATA.status_nodes.length;
  const snapshots = [];
  let state = new Uint8Array(size);
  snapshots.push(state.slice());
  for (let i = 0; i < count; i++) {
    state[st.node[i]] = st.to[i];
    if ((i + 1) % SNAPSHOT === 0) snapshots.push(state.slice());
  }
  const children = new Map();
  for (const n of nodes) {
    if (!children.has(n.parent)) children.set(n.parent, []);
    children.get(n.parent).push(n);
  }
  const statusIndex = new Map(DATA.status_nodes.map((id, i) => [id, i]));

  function prefix(t) { // events 0..k-1 are at or before t
    let lo = 0, hi = count;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (reach[mid] <= t) lo = mid + 1; else hi = mid; }
    return lo;
  }

  function at(t) {
    const k = prefix(t);
    const s = Math.floor(k / SNAPSHOT);
    const found = snapshots[s].slice();
    for (let i = s * SNAPSHOT; i < k; i++) found[st.node[i]] = st.to[i];
    return found;
  }

  // The state as `inspect --at` prints it, one span a line.
  function render(target, t) {
    const found = at(t);
    const lines = document.createDocumentFragment();
    let first = true;
    const visit = (node, depth) => {
      const status = STATUS[found[statusIndex.get(node.id)] || 0];
      if (!first) lines.appendChild(document.createTextNode("\n"));
      first = false;
      lines.appendChild(document.createTextNode("    ".repeat(depth)));
      const span = el("span", { class: "st-" + status, title: node.id + " (" + node.kind + ")" },
        node.name + " [" + MARK[status] + "]");
      lines.appendChild(span);
      for (const child of children.get(node.id) || []) visit(child, depth + 1);
    };
    for (const root of children.get(null) || []) visit(root, 0);
    target.replaceChildren(lines);
  }
  return { render, index };
})();

// -- the time everything is shown at ---------------------------------------
const scrubber = document.getElementById("scrubber");
const scrubInput = document.getElementById("scrub-input");
const scrubTime = document.getElementById("scrub-time");
const treeState = document.getElementById("tree-state");
let now = 0;

function setTime(t, from) {
  now = t;
  if (from !== scrubber) scrubber.value = String(t);
  if (from !== scrubInput) scrubInput.value = String(t);
  scrubTime.textContent = "t = " + t + " s";
  Tree.render(treeState, t);
  Timeline.cursor(t);
}

scrubber.addEventListener("input", () => setTime(parseFloat(scrubber.value), scrubber));
scrubInput.addEventListener("change", () => {
  const t = parseFloat(scrubInput.value);
  if (Number.isFinite(t)) setTime(t, scrubInput);
});

// -- the timeline: a row per agent, a bar per attempt ----------------------
const Timeline = (() => {
  const box = document.getElementById("timeline-box");
  const root = document.getElementById("timeline");
  const attempts = DATA.attempts;
  const waits = DATA.waits;
  const agents = DATA.agents;
  const end = Math.max(DATA.sim_time, 1e-9);
  const LEFT = 110, RIGHT = 12, TOP = 22, ROW = 46, BAR = 24;
  let view = [0, end];
  let selected = null;
  let cursorLine = null;
  let width = 800;

  const x = (t) => LEFT + (t - view[0]) / (view[1] - view[0]) * (width - LEFT - RIGHT);
  const timeOf = (px) => view[0] + (px - LEFT) / (width - LEFT - RIGHT) * (view[1] - view[0]);

  function niceStep(span, target) {
    const raw = span / target;
    const power = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * power >= raw) return m * power;
    return 10 * power;
  }

  function draw() {
    width = Math.max(box.clientWidth, 400);
    const height = TOP + ROW * agents.length + 8;
    root.setAttribute("viewBox", `0 0 ${width} ${height}`);
    root.setAttribute("height", String(height));
    const parts = document.createDocumentFragment();
    const defs = svg("defs");
    for (const who of ["system", "operator"]) {
      const pattern = svg("pattern", { id: "hatch-" + who, width: 6, height: 6,
        patternUnits: "userSpaceOnUse", patternTransform: "rotate(45)" });
      pattern.appendChild(svg("rect", { width: 6, height: 6, fill: `var(--${who})` }));
      pattern.appendChild(svg("line", { x1: 0, y1: 0, x2: 0, y2: 6, stroke: "#222", "stroke-width": 1.6 }));
      defs.appendChild(pattern);
    }
    parts.appendChild(defs);
    const step = niceStep(view[1] - view[0], Math.max(2, Math.floor(width / 110)));
    for (let t = Math.ceil(view[0] / step) * step; t <= view[1]; t += step) {
      parts.appendChild(svg("line", { class: "grid", x1: x(t), x2: x(t), y1: TOP - 4, y2: height }));
      parts.appendChild(svg("text", { class: "tick", x: x(t), y: 12, "text-anchor": "middle" },
        String(Math.round(t * 100) / 100)));
    }
    agents.forEach((agent, row) => {
      parts.appendChild(svg("text", { class: "agent", x: 6, y: TOP + row * ROW + BAR / 2 + 4 }, agent));
    });
    const rowOf = new Map(agents.map((a, i) => [a, i]));
    const visible = attempts.filter((a) => a.t_end >= view[0] && a.t_start <= view[1]);
    const labelled = visible.length <= 2000;
    for (const a of visible) {
      const y = TOP + rowOf.get(a.agent) * ROW;
      const x0 = Math.max(x(a.t_start), LEFT), x1 = Math.min(x(a.t_end), width - RIGHT);
      const w = Math.max(x1 - x0, 0.8);
      const failed = a.outcome !== "success";
      const bar = svg("rect", { class: "bar" + (a === selected ? " selected" : ""), x: x0, y, width: w,
        height: BAR, fill: failed ? `url(#hatch-${a.performer})` : `var(--${a.performer})` });
      bar.dataset.attempt = String(a.index);
      const title = `${a.node}\n${a.skill} by ${a.by} (${a.performer})\n` +
        `${fmt("t", a.t_start)}\u2013${fmt("t", a.t_end)} s: ${a.outcome}` +
        (a.cause ? `\ncause: ${a.cause}` : "") +
        (a.switch_wait ? `\nfirst ${fmt("t", a.switch_wait)} s: hand-off` : "");
      bar.appendChild(svg("title", {}, title));
      parts.appendChild(bar);
      if (a.switch_wait > 0) {
        const sw = Math.min(x(a.t_start + a.switch_wait), x1) - x0;
        if (sw > 0.5) parts.appendChild(svg("rect", { x: x0, y: y + BAR - 5, width: sw, height: 5,
          fill: "white", opacity: 0.7, "pointer-events": "none" }));
      }
      if (a.outcome === "catastrophic") {
        const cx = x(a.t_end);
        parts.appendChild(svg("path", { d: `M${cx - 5},${y - 7} L${cx + 5},${y - 7} L${cx},${y}`,
          fill: "var(--repair)" }, undefined));
      }
      if (labelled && a.label.length * 6 + 6 < w) { // only a name that fits
        const label = svg("text", { class: "label", x: x0 + 3, y: y + BAR / 2 + 4 }, a.label);
        parts.appendChild(label);
      }
    }
    for (const wt of waits) {
      const until = wt.t_granted === null ? end : wt.t_granted;
      if (until < view[0] || wt.t_queued > view[1] || !rowOf.has(wt.agent)) continue;
      const y = TOP + rowOf.get(wt.agent) * ROW + BAR + 3;
      const x0 = Math.max(x(wt.t_queued), LEFT);
      const rect = svg("rect", { x: x0, y, width: Math.max(Math.min(x(until), width - RIGHT) - x0, 0.8),
        height: 7, fill: "var(--wait)" });
      rect.appendChild(svg("title", {}, `${wt.node} waited for the operator ` +
        `${fmt("t", wt.t_queued)}\u2013${wt.t_granted === null ? "end" : fmt("t", wt.t_granted)} s` +
        (wt.waiting_for ? ` (busy with ${wt.waiting_for})` : "")));
      parts.appendChild(rect);
    }
    for (const r of DATA.repairs) {
      if (r.t_end < view[0] || r.t_start > view[1] || !rowOf.has(r.agent)) continue;
      const x0 = Math.max(x(r.t_start), LEFT);
      const strip = svg("rect", { class: "repair", x: x0, y: TOP + rowOf.get(r.agent) * ROW,
        width: Math.max(Math.min(x(r.t_end), width - RIGHT) - x0, 0.8), height: 5, fill: "var(--repair)" });
      strip.appendChild(svg("title", {}, `repair by the ${r.by}, ` +
        `${fmt("t", r.t_start)}\u2013${fmt("t", r.t_end)} s: ${r.detail}`));
      parts.appendChild(strip);
    }
    cursorLine = svg("line", { id: "cursor", y1: TOP - 6, y2: height });
    parts.appendChild(cursorLine);
    root.replaceChildren(parts);
    cursor(now);
  }

  function cursor(t) {
    if (!cursorLine) return;
    const shown = t >= view[0] && t <= view[1];
    cursorLine.setAttribute("x1", x(t));
    cursorLine.setAttribute("x2", x(t));
    cursorLine.style.display = shown ? "" : "none";
  }

  function zoom(factor, centre) {
    const span = Math.min((view[1] - view[0]) * factor, end);
    let lo = centre - (centre - view[0]) * (span / (view[1] - view[0]));
    lo = Math.min(Math.max(lo, 0), end - span);
    view = [lo, lo + span];
    draw();
  }

  root.addEventListener("click", (event) => {
    const rect = root.getBoundingClientRect();
    const px = (event.clientX - rect.left) * (width / rect.width);
    const target = event.target.closest("rect.bar");
    if (target) {
      Attempts.select(attempts[Number(target.dataset.attempt)]);
    }
    if (px >= LEFT) setTime(Math.round(timeOf(px) * 10) / 10);
  });
  root.addEventListener("wheel", (event) => {
    event.preventDefault();
    const rect = root.getBoundingClientRect();
    const px = (event.clientX - rect.left) * (width / rect.width);
    zoom(event.deltaY > 0 ? 1.25 : 0.8, timeOf(Math.max(px, LEFT)));
  }, { passive: false });
  document.getElementById("zoom-in").addEventListener("click", () => zoom(0.5, now));
  document.getElementById("zoom-out").addEventListener("click", () => zoom(2, now));
  document.getElementById("zoom-all").addEventListener("click", () => { view = [0, end]; draw(); });
  window.addEventListener("resize", draw);

  function select(a) { selected = a; draw(); }
  return { draw, cursor, select };
})();

// -- tables with filters and paging ----------------------------------------
function filteredTable({ rows, columns, body, counter, more, filters, onSelect, detail }) {
  let shown = PAGE;
  let matching = rows;
  let selectedRow = null;
  // columns copied out of a nested object (the lookahead's terms): the
  // detail shows the object itself
  const titles = new Set(columns.filter((c) => c.length > 3).map((c) => c[0]));

  function apply() {
    matching = rows.filter((row) => filters.every(([key, input]) => !input.value || row[key] === input.value));
    shown = PAGE;
    fill();
  }

  function fill() {
    const frag = document.createDocumentFragment();
    for (const row of matching.slice(0, shown)) {
      const tr = el("tr");
      tr.dataset.index = String(row.index);
      if (row === selectedRow) tr.classList.add("selected");
      for (const [key, , cls, digits] of columns) {
        const td = el("td", cls ? { class: cls } : {}, fmt(key, row[key], digits));
        if (key === "outcome") td.classList.add("out-" + row.outcome);
        tr.appendChild(td);
      }
      // a row is reached by Tab and chosen by Enter or Space, as by a click
      tr.tabIndex = 0;
      tr.addEventListener("click", () => select(row));
      tr.addEventListener("keydown", (event) => {
        if (event.key === "Enter" || event.key === " ") {
          event.preventDefault();
          select(row);
        }
      });
      frag.appendChild(tr);
    }
    body.replaceChildren(frag);
    counter.textContent = `${Math.min(shown, matching.length)} of ${matching.length} shown` +
      (matching.length !== rows.length ? ` (${rows.length} in all)` : "");
    more.hidden = shown >= matching.length;
  }

  function select(row) {
    selectedRow = row;
    const table = el("table", { class: "detail" });
    for (const [key, value] of Object.entries(row)) {
      if (key === "index" || key === "label" || titles.has(key)) continue;
      const tr = el("tr");
      tr.appendChild(el("td", {}, key));
      const td = el("td");
      td.appendChild(detailValue(value));
      tr.appendChild(td);
      table.appendChild(tr);
    }
    detail.replaceChildren(table);
    for (const tr of body.querySelectorAll("tr")) {
      tr.classList.toggle("selected", tr.dataset.index === String(row.index));
    }
    onSelect(row);
  }

  more.addEventListener("click", () => { shown += PAGE; fill(); });
  for (const [, input] of filters) input.addEventListener("change", apply);
  apply();
  return { select };
}

function options(select, values) {
  for (const v of [...new Set(values)].sort()) select.appendChild(el("option", { value: v }, v));
}

const Decisions = (() => {
  const rows = DATA.decisions;
  const node = document.getElementById("filter-node");
  const skill = document.getElementById("filter-skill");
  const initiator = document.getElementById("filter-initiator");
  options(node, rows.map((d) => d.node));
  options(skill, rows.map((d) => d.skill));
  options(initiator, rows.map((d) => d.initiator));
  return filteredTable({
    rows,
    columns: DATA.decision_columns,
    body: document.querySelector("#decisions tbody"),
    counter: document.getElementById("decisions-count"),
    more: document.getElementById("decisions-more"),
    filters: [["node", node], ["skill", skill], ["initiator", initiator]],
    detail: document.getElementById("decision-detail"),
    onSelect: (d) => setTime(d.t),
  });
})();

const Attempts = (() => {
  const rows = DATA.attempts;
  const node = document.getElementById("attempt-node");
  const outcome = document.getElementById("attempt-outcome");
  options(node, rows.map((a) => a.node));
  options(outcome, rows.map((a) => a.outcome));
  const table = filteredTable({
    rows,
    columns: DATA.attempt_columns,
    body: document.querySelector("#attempts tbody"),
    counter: document.getElementById("attempts-count"),
    more: document.getElementById("attempts-more"),
    filters: [["node", node], ["outcome", outcome]],
    detail: document.getElementById("attempt-detail"),
    onSelect: (a) => { Timeline.select(a); setTime(a.t_start); },
  });
  return { select: (a) => table.select(a) };
})();

// -- learning curves: observed, predicted before each trial, fitted --------
function niceStep(range, ticks = 4) {
  const raw = range / ticks;
  const power = Math.pow(10, Math.floor(Math.log10(raw)));
  return [1, 2, 5, 10].find((m) => m * power >= raw) * power;
}

function drawCurve(curve) {
  const W = 460, H = 250, L = 46, R = 10, T = 24, B = 34;
  const n = curve.times.length;
  const values = [...curve.times, ...curve.predictions.filter((p) => p !== null)];
  const fitAt = (k) => curve.fit[0] * Math.log(k) + curve.fit[1];
  if (curve.fit) for (let k = 1; k <= n + 1; k += 0.25) values.push(fitAt(k));
  // round ticks (1, 2 or 5 times a power of ten), the axis ending on one
  const step = niceStep(Math.max(...values) - Math.min(0, ...values) || 1);
  const top = Math.ceil(Math.max(...values) / step) * step || step;
  const bottom = Math.min(0, Math.floor(Math.min(...values) / step) * step);
  const x = (k) => L + (k - 1) / Math.max(n, 1) * (W - L - R);
  const y = (v) => H - B - (v - bottom) / (top - bottom) * (H - T - B);
  const box = el("div", { class: "curve" });
  const plot = svg("svg", { width: W, height: H, viewBox: `0 0 ${W} ${H}` });
  plot.appendChild(svg("text", { class: "title", x: L, y: 14 }, `${curve.operator}: ${curve.skill}`));
  plot.appendChild(svg("line", { x1: L, x2: W - R, y1: H - B, y2: H - B, stroke: "#999" }));
  plot.appendChild(svg("line", { x1: L, x2: L, y1: T, y2: H - B, stroke: "#999" }));
  const every = Math.max(1, Math.ceil(n / 12)); // whole trials only
  for (let k = 1; k <= n + 1; k += every) {
    plot.appendChild(svg("text", { x: x(k), y: H - B + 14, "text-anchor": "middle" }, String(k)));
  }
  plot.appendChild(svg("text", { x: (W + L) / 2, y: H - 4, "text-anchor": "middle" }, "trial k"));
  for (let v = bottom; v <= top + step / 2; v += step) {
    plot.appendChild(svg("line", { x1: L - 3, x2: L, y1: y(v), y2: y(v), stroke: "#999" }));
    plot.appendChild(svg("text", { x: L - 5, y: y(v) + 3, "text-anchor": "end" },
      String(Number(v.toPrecision(6)))));
  }
  // the axis's name along it, clear of the title above the plot
  const middle = (T + H - B) / 2;
  plot.appendChild(svg("text", { x: 11, y: middle, "text-anchor": "middle",
    transform: `rotate(-90 11 ${middle})` }, "time (s)"));
  if (curve.fit) {
    let d = "";
    for (let k = 1; k <= n + 1; k += 0.1) d += (d ? " L" : "M") + x(k).toFixed(1) + "," + y(fitAt(k)).toFixed(1);
    plot.appendChild(svg("path", { d, fill: "none", stroke: "#2ca02c", "stroke-width": 1.5, opacity: 0.8 }));
  }
  let observed = "";
  curve.times.forEach((v, i) => { observed += (i ? " L" : "M") + x(i + 1) + "," + y(v); });
  plot.appendChild(svg("path", { d: observed, fill: "none", stroke: "var(--system)" }));
  curve.times.forEach((v, i) => {
    const dot = svg("circle", { cx: x(i + 1), cy: y(v), r: 3.5, fill: "var(--system)" });
    dot.appendChild(svg("title", {}, `trial ${i + 1}: ${v.toFixed(1)} s`));
    plot.appendChild(dot);
  });
  curve.predictions.forEach((p, i) => {
    if (p === null) return;
    const mark = svg("rect", { x: x(i + 1) - 3.5, y: y(p) - 3.5, width: 7, height: 7, fill: "none",
      stroke: "var(--operator)", "stroke-width": 1.5 });
    mark.appendChild(svg("title", {}, `N(${i}) before trial ${i + 1}: ${p.toFixed(1)} s`));
    plot.appendChild(mark);
  });
  box.appendChild(plot);
  box.appendChild(el("div", { class: "note" },
    `\u25cf observed  \u25a1 predicted before the trial  \u2014 ${curve.fit_note}`));
  return box;
}

const curves = document.getElementById("curves");
if (curves) for (const curve of DATA.curves) curves.appendChild(drawCurve(curve));

Timeline.draw();
setTime(0);
document.body.dataset.ready = "true";
