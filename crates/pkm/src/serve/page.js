"use strict";
const $ = (id) => document.getElementById(id);
const DEG = 180 / Math.PI;
// The server takes JSON bodies only (a cross-origin form cannot send this type); the page's
// cookie (set when the launch link was opened) authenticates every request.
const JSON_HEADERS = { "Content-Type": "application/json" };
// The 11 numbers: lengths in mm, angles in degrees on the page; m and rad in requests.
// Each with its plain words; the paper's symbol beside them.
const VARS = [
  ["R1", "mm", 100, 700, "limb 1's base radius"], ["R2", "mm", 100, 700, "limb 2's base radius"],
  ["R3", "mm", 100, 700, "limb 3's base radius"], ["R4", "mm", -200, 200, "limb 4's hinge offset, ds"],
  ["β2", "°", 0, 180, "limb 2's base angle, βFD"], ["β3", "°", 0, 180, "limb 3's base angle, βFI"],
  ["r1", "mm", 50, 450, "limb 1's platform radius"], ["r2", "mm", 50, 450, "limb 2's platform radius"],
  ["r3", "mm", 50, 450, "limb 3's platform radius"], ["α2", "°", 0, 180, "limb 2's platform angle, βMD"],
  ["α3", "°", 0, 180, "limb 3's platform angle, βMI"]];
const COLORS = ["#0072b2", "#d55e00", "#009e73", "#cc79a7"];
let info = null, answer = null, inFlight = false, pending = false, job = null, checks = 0;
// For scripts driving the page (the browser test): the layout in m and rad, and whether a check
// is still to come.
window.pkmValues = () => values();
window.pkmBusy = () => inFlight || pending;

function values() {
  return VARS.map((v, k) => {
    const x = parseFloat(document.querySelector(`#vars input[type=number][data-k="${k}"]`).value);
    return v[1] === "mm" ? x / 1000 : x / DEG;
  });
}
function setValues(g) {
  g.forEach((x, k) => {
    const shown = VARS[k][1] === "mm" ? x * 1000 : x * DEG;
    for (const el of document.querySelectorAll(`#vars input[data-k="${k}"]`)) el.value = +shown.toFixed(3);
  });
}
let inlineExercise = null;
// The prescription made on the page: the core's generated exercise (seated, its defaults written
// out, the patient inline), its knee and hip samples, a patient file given instead of a height.
let rxPrescription = null, rxSamples = null, rxPatientFile = null, rxReach = null;
const inlineRobots = {};
function robotName() { return $("robot").value; }
// A preset by name; a dropped robot file as the description itself.
function robotSpec() { return inlineRobots[robotName()] || robotName(); }
function model() { return { robot: robotSpec(), geometry_values: values(), label: $("preset").value || undefined }; }
function limits() {
  const l = { profile: $("profile").value };
  const s = parseFloat($("stroke").value), a = parseFloat($("angle").value);
  if (s > 0) l.stroke_margin_mm = s;
  if (a > 0) l.angle_margin_deg = a;
  const tm = parseFloat($("tol_mm").value), td = parseFloat($("tol_deg").value);
  if (tm > 0 || td > 0) l.tolerance = [tm || 0, td || 0];
  return l;
}
// An exercise with the patient's force (a lab folder, a force file) brings its own load: a
// constant one is then not sent (the core refuses both).
function ownForce() {
  const r = info && info.robots.find((x) => x.name === robotName());
  const made = r && r.exercises ? r.exercises.find((e) => e[0] === $("exercise").value) : null;
  if (made) return !!made[3];
  // A prescription's patient with masses brings the leg's weight.
  if ($("exercise").value === "__rx") return !!(rxPrescription && rxPrescription.patient && rxPrescription.patient.mass);
  if ($("exercise").value !== "__file" || !inlineExercise) return false;
  const v = Object.values(inlineExercise)[0] || {};
  return !!(v.force || v.force_file);
}
function load() { return ownForce() ? undefined : { force_N: [parseFloat($("fx").value) || 0, 0, parseFloat($("fz").value) || 0] }; }
function showLoad() {
  const own = ownForce();
  for (const id of ["fx", "fz"]) { $(id).disabled = own; $(id).title = own ? "the exercise carries the patient's force" : "N"; }
  $("own-force").hidden = !own;
}
function exerciseOf(v) { return v === "__file" ? { inline: inlineExercise } : v === "__rx" ? { prescription: rxPrescription } : { name: v }; }
function exercise() { return exerciseOf($("exercise").value); }
// The holes: the robot's bored ones, or a catalogue file's (sent as its text).
let fileCatalogue = null;
function catalogueSpec() { return $("catalogue").value === "__file" ? fileCatalogue.catalogue : "built"; }
async function readFile(input, kind) {
  const f = input.files[0]; if (!f) return null;
  const text = await f.text();
  try { return await post("read", { kind, name: f.name, text }); }
  catch (e) { $("job").textContent = `${f.name}: ${e.message}`; return null; }
}
// A lab folder's files chosen together: the server picks the pose, length and force files.
async function readLab(input) {
  const fs = [...input.files], rel = fs[0].webkitRelativePath || "";
  const name = rel.includes("/") ? rel.split("/")[0] : "lab-folder";
  const files = await Promise.all(fs.map(async (f) => ({ name: f.name, text: await f.text() })));
  try { return await post("read", { kind: "lab", name, files, robot: robotSpec() }); }
  catch (e) { $("job").textContent = `${name}: ${e.message}`; return null; }
}
// Any question, its request edited as JSON: its fields and their descriptions come from the
// question's schema, so every field of every request is reachable from the page.
let schemas = null;
async function schemaOf(q) {
  if (!schemas) schemas = await (await fetch("/api/schema")).json();
  return schemas[q];
}
async function askFields() {
  const q = $("ask-q").value, s = await schemaOf(q);
  const props = s.request.properties || {};
  $("ask-fields").replaceChildren(...Object.entries(props).map(([name, p]) => {
    const d = document.createElement("div");
    d.textContent = `${name}: ${(p.description || "").split("\n")[0]}`;
    return d;
  }));
  $("ask-q").title = s.summary;
}
// The form's parts, by the request field they fill; a question that searches its own layouts
// gets the robot alone.
function fromForm(props, q) {
  const own = (info.question_list.find((x) => x.name === q) || {}).own_layouts;
  const parts = { model: own ? () => ({ robot: robotSpec() }) : model, exercise: exercise, load: load, limits: limits, robot: robotSpec, exercises: () => [exercise()] };
  const r = {};
  for (const name of Object.keys(props)) if (parts[name]) { const v = parts[name](); if (v !== undefined) r[name] = v; }
  return r;
}
async function askRun() {
  const q = $("ask-q").value;
  let body;
  try { body = JSON.parse($("ask-body").value || "{}"); }
  catch (e) { $("ask-verdict").textContent = `request: not JSON (${e.message})`; $("ask-out").textContent = ""; return; }
  $("ask-verdict").textContent = `${q}: asking…`; $("ask-out").textContent = "";
  try {
    const a = await post(q, body);
    const verdict = a.verdict ? (typeof a.verdict === "string" ? a.verdict : JSON.stringify(a.verdict)) : ("usable" in a ? (a.usable ? "usable" : "not usable") : "answered");
    const why = a.reason ? ` — ${a.reason.text || a.reason}` : "";
    $("ask-verdict").textContent = `${q}: ${verdict}${why}`;
    const text = JSON.stringify(a, null, 1);
    $("ask-out").textContent = text.length > 20000 ? text.slice(0, 20000) + "\n… (" + text.length + " characters)" : text;
  } catch (e) { $("ask-verdict").textContent = `${q}: ${e.message}`; }
}
function checkRequest() {
  return { model: model(), exercise: exercise(), load: load(), limits: limits(), series: 800 };
}

async function post(question, body) {
  const r = await fetch(`/api/${question}`, { method: "POST", headers: JSON_HEADERS, body: JSON.stringify(body) });
  const j = await r.json();
  if (!r.ok) throw new Error(errorText(j));
  return j;
}
// A certificate's first failure in words: the constraint, its limb and where it fails.
function certFailure(f) {
  if (!f) return "undecided (raise the box budget)";
  const c = f.constraint || {};
  return `${c.kind || f.kind}${c.limb ? " of limb " + c.limb : ""} from ${fix(f.t[0], 3)} to ${fix(f.t[1], 3)} s`;
}
// The server's `{field, value, reason}` for a person, the field named.
function errorText(j) { return `${j.field ? j.field + ": " : ""}${j.reason}${j.value ? " (" + j.value + ")" : ""}`; }

// Coalesced: one check in flight; a change during it asks for one more with the latest values.
// The page's state in its address, for a shareable link: robot, exercise, profile, layout (a
// preset's name, or its 11 numbers in m and rad), margins, tolerance (mm,deg) and load. The token
// is never part of it (the launch link's is traded for a cookie and dropped).
function writeUrl() {
  const q = new URLSearchParams();
  if (!inlineRobots[robotName()]) q.set("robot", robotName());
  if ($("exercise").value === "__rx") writeRx(q);
  else if ($("exercise").value && $("exercise").value !== "__file") q.set("exercise", $("exercise").value);
  q.set("profile", $("profile").value);
  if ($("preset").value) q.set("geometry", $("preset").value);
  else q.set("values", values().map((v) => +v.toPrecision(7)).join(","));
  for (const id of ["stroke", "angle"]) if (parseFloat($(id).value)) q.set(id, $(id).value);
  if ($("tol_mm").value !== "" || $("tol_deg").value !== "") q.set("tolerance", `${$("tol_mm").value},${$("tol_deg").value}`);
  if (!ownForce() && ($("fx").value !== "45" || $("fz").value !== "-45")) q.set("load", `${$("fx").value},${$("fz").value}`);
  history.replaceState(null, "", `/?${q}`);
}
// Read a link's state; what cannot be used is named, never silently dropped.
function readUrl(presets, exercises) {
  const q = new URLSearchParams(location.search), bad = [];
  const choose = (id, field) => {
    const v = q.get(field); if (v === null) return;
    if ([...$(id).options].some((o) => o.value === v)) $(id).value = v; else bad.push(`${field}: no ${v} here`);
  };
  const robot = q.get("robot");
  if (robot !== null) { choose("robot", "robot"); presets(); exercises(); }
  const g = q.get("geometry");
  if (g !== null) {
    const r = info.robots.find((x) => x.name === robotName()), p = r.layouts.find(([n]) => n === g);
    if (p) { $("preset").value = p[0]; setValues(p[1]); } else bad.push(`geometry: ${robotName()} has no layout ${g}`);
  }
  const v = q.get("values");
  if (v !== null) {
    const xs = v.split(",").map(Number);
    if (xs.length === 11 && xs.every(Number.isFinite)) { setValues(xs); $("preset").value = presetOf(values()); } else bad.push("values: 11 numbers (m and rad)");
  }
  choose("exercise", "exercise");
  choose("profile", "profile");
  for (const id of ["stroke", "angle"]) {
    const x = q.get(id); if (x === null) continue;
    if (Number.isFinite(parseFloat(x)) && parseFloat(x) >= 0) $(id).value = x; else bad.push(`${id}: a margin ≥ 0`);
  }
  const pair = (field, ids) => {
    const x = q.get(field); if (x === null) return;
    const parts = x.split(",");
    if (parts.length === 2 && parts.every((p) => p === "" || Number.isFinite(parseFloat(p)))) parts.forEach((p, k) => { $(ids[k]).value = p; });
    else bad.push(`${field}: two numbers a,b`);
  };
  pair("tolerance", ["tol_mm", "tol_deg"]);
  pair("load", ["fx", "fz"]);
  const rx = readRx(q, bad);
  for (const k of q.keys()) if (!["robot", "geometry", "values", "exercise", "profile", "stroke", "angle", "tolerance", "load"].concat(RX_KEYS).includes(k)) bad.push(`${k}: not a setting of this page`);
  if (bad.length) $("job").textContent = `link: ${bad.join("; ")}`;
  return rx;
}
// A prescription in the link: `prescription=knee-extension&from=90&to=60&speed=10&height=1.75&
// side=right&seat=auto` (and hold, reps, knee, mass, holes=built).
const RX_KEYS = ["prescription", "from", "to", "speed", "duration", "hold", "reps", "knee", "height", "mass", "side", "hip", "seat", "holes"];
const RX_NUMBERS = [["from", "rx-from"], ["to", "rx-to"], ["speed", "rx-speed"], ["duration", "rx-duration"], ["hold", "rx-hold"], ["reps", "rx-reps"], ["knee", "rx-knee"], ["height", "rx-height"], ["mass", "rx-mass"], ["hip", "rx-hip"]];
function writeRx(q) {
  q.set("prescription", $("rx-kind").value);
  for (const [key, id] of RX_NUMBERS) {
    if ((key === "height" || key === "mass") && rxPatientFile) continue;
    if (key === "knee" && $("rx-kind").value !== "tibial-rotation") continue;
    if (key === "speed" && $("rx-duration").value !== "") continue;
    if ($(id).value !== "" && !(key === "hold" && $(id).value === "1") && !(key === "reps" && $(id).value === "1")) q.set(key, $(id).value);
  }
  if (!rxPatientFile) q.set("side", $("rx-side").value);
  if ($("rx-seat").value === "auto") q.set("seat", "auto");
  if ($("rx-holes").checked && $("catalogue").value === "built") q.set("holes", "built");
}
function readRx(q, bad) {
  const kind = q.get("prescription");
  const given = RX_KEYS.filter((k) => q.get(k) !== null);
  if (kind === null) {
    if (given.length) bad.push(`${given.join(", ")}: only with prescription=`);
    return false;
  }
  if (![...$("rx-kind").options].some((o) => o.value === kind)) { bad.push(`prescription: ${kind} is not a kind this page makes (knee-extension, heel-slide, tibial-rotation)`); return false; }
  $("rx-kind").value = kind;
  for (const [key, id] of RX_NUMBERS) {
    const x = q.get(key); if (x === null) continue;
    if (Number.isFinite(parseFloat(x))) $(id).value = x; else bad.push(`${key}: a number`);
  }
  const side = q.get("side");
  if (side !== null) { if (side === "right" || side === "left") $("rx-side").value = side; else bad.push("side: right or left"); }
  const seat = q.get("seat");
  if (seat !== null) { if (seat === "auto" || seat === "patient") $("rx-seat").value = seat; else bad.push("seat: auto or patient"); }
  const holes = q.get("holes");
  if (holes !== null) { if (holes === "built") $("rx-holes").checked = true; else bad.push("holes: built (a catalogue file cannot be in a link)"); }
  rxAngleNames();
  return true;
}
function recheck() {
  writeUrl();
  showLoad();
  if (inFlight) { pending = true; return; }
  inFlight = true; pending = false;
  post("check", checkRequest()).then((a) => { answer = a; show(); })
    .catch((e) => { answer = null; $("verdict").className = "infeasible"; $("verdict").textContent = "error"; $("why").textContent = e.message; })
    .finally(() => { inFlight = false; if (pending) recheck(); });
}

// The badge is the core's verdict (the acceptance gate, with the lab's near-singular warning),
// never a rule of the page's own.
const BADGES = { "FEASIBLE": "feasible", "NEAR SINGULAR": "near", "INFEASIBLE": "infeasible", "NOT USABLE": "infeasible" };
function verdictOf(a) {
  const v = a.verdict || (a.usable ? "FEASIBLE" : "INFEASIBLE");
  return [BADGES[v] || "infeasible", v];
}
// A number for a person; never a script error on a field that is absent.
function fix(x, digits) { return typeof x === "number" && isFinite(x) ? x.toFixed(digits) : "?"; }
function show() {
  const a = answer; if (!a) return;
  const [cls, text] = verdictOf(a);
  $("verdict").className = cls; $("verdict").textContent = text; $("verdict").dataset.n = ++checks;
  let why = a.reason ? a.reason.text : "";
  if (!why && a.near_singular && a.near_singular.length) {
    const s = a.near_singular[0];
    why = `near singular from t = ${fix(s.t_start, 2)} to ${fix(s.t_end, 2)} s (min OTS ${fix(s.min_ots_deg, 2)}°, |det Φx| ≥ ${fix(s.min_abs_det, 4)}; the lab's criterion)`;
  }
  if (!why) why = `margins: stroke ${Math.min(...a.margins.stroke_mm).toFixed(1)} mm, OTS ≥ ${a.margins.min_ots_deg.toFixed(2)}°, |det| ≥ ${a.margins.min_abs_det.toFixed(4)}`;
  $("why").textContent = why;
  marginsTable(a);
  const s = a.series, n = s.t.length;
  $("t").max = n - 1;
  if (+$("t").value > n - 1) $("t").value = n - 1;
  plots(a); scrub();
}
function marginsTable(a) {
  const m = a.margins, L = a.limits;
  const cell = (v, bad) => `<td class="${bad ? "bad" : ""}">${v}</td>`;
  let h = "<tr><th>limb</th><th>stroke margin (mm)</th><th>max joint angle (°)</th><th>angle margin (°)</th><th>max |F| (N)</th><th>headroom (N)</th></tr>";
  for (let i = 0; i < 4; i++) {
    h += `<tr><td>${i + 1}</td>${cell(m.stroke_mm[i].toFixed(1), m.stroke_mm[i] < 0)}${cell(m.max_joint_angle_deg[i].toFixed(1), false)}` +
      `${cell(m.joint_angle_margin_deg[i].toFixed(1), m.joint_angle_margin_deg[i] < 0)}${cell(m.limb_max_abs_force_N[i].toFixed(1), false)}` +
      `${cell(m.force_headroom_N ? m.force_headroom_N[i].toFixed(1) : "–", m.force_headroom_N && m.force_headroom_N[i] < 0)}</tr>`;
  }
  $("margins").innerHTML = h;
  const lines = [];
  for (const c of a.crossings || []) lines.push(`Type-II crossing at t = ${fix(c.t, 3)} s (det Φx = 0)`);
  for (const v of a.stroke_violations || []) lines.push(`limb ${v.limb} leaves its stroke from ${fix(v.first_t, 2)} to ${fix(v.last_t, 2)} s, by up to ${fix(v.worst_excess_mm, 2)} mm at t = ${fix(v.worst_t, 2)} s`);
  for (const v of a.angle_violations || []) lines.push(`limb ${v.limb} joint angle up to ${fix(v.worst_angle_deg, 1)}° (limit ${fix(v.limit_deg, 1)}°) from ${fix(v.first_t, 2)} to ${fix(v.last_t, 2)} s`);
  for (const v of a.limit_violations || []) lines.push(`${(v.constraint && v.constraint.kind) || "limit"}${v.constraint && v.constraint.limb ? " of limb " + v.constraint.limb : ""} past its limit ${fix(v.limit, 3)} from ${fix(v.first_t, 2)} to ${fix(v.last_t, 2)} s (worst ${fix(v.worst, 3)} at t = ${fix(v.worst_t, 2)} s)`);
  // Text, not markup: the lines hold numbers and field names only, but stay text anyway.
  $("violations").textContent = "";
  lines.forEach((l, k) => { if (k) $("violations").appendChild(document.createElement("br")); $("violations").appendChild(document.createTextNode(l)); });
}

function niceTicks(lo, hi, n) {
  const span = hi - lo; if (!(span > 0) || !isFinite(span)) return [];
  const raw = span / n, p = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / p;
  const step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * p, out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}
function tickText(v) { return String(+v.toPrecision(6)); }
function plot(id, title, t, ys, opts) {
  const c = $(id), g = c.getContext("2d"), W = c.width, H = c.height, L = 48, R = 8, T = 18, B = 22;
  c.setAttribute("aria-label", title);
  g.clearRect(0, 0, W, H);
  let lo = Infinity, hi = -Infinity;
  for (const y of ys) for (const v of y.v) if (v !== null && isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  for (const h of opts.lines || []) { lo = Math.min(lo, h.y); hi = Math.max(hi, h.y); }
  if (!(hi > lo)) { hi = lo + 1; lo -= 1; }
  const pad = (hi - lo) * 0.06; lo -= pad; hi += pad;
  const t0 = t[0], t1 = t[t.length - 1] || 1;
  const X = (x) => L + (x - t0) / (t1 - t0 || 1) * (W - L - R), Y = (y) => T + (hi - y) / (hi - lo) * (H - T - B);
  g.strokeStyle = "#999"; g.strokeRect(L, T, W - L - R, H - T - B);
  g.fillStyle = "#222"; g.font = "12px sans-serif"; g.fillText(title, L, 13);
  g.fillStyle = "#666"; g.font = "10px sans-serif";
  // Round ticks (steps of 1, 2 or 5 times a power of ten), about four a side.
  for (const v of niceTicks(lo, hi, 4)) {
    g.fillText(tickText(v), 2, Y(v) + 3);
    g.strokeStyle = "#eee"; g.beginPath(); g.moveTo(L + 1, Y(v)); g.lineTo(W - R - 1, Y(v)); g.stroke();
  }
  for (const v of niceTicks(t0, t1, 5)) { const x = X(v); g.fillStyle = "#666"; g.fillText(`${tickText(v)}${v === 0 ? " s" : ""}`, x - 6, H - 6); }
  for (const s of opts.spans || []) { g.fillStyle = "rgba(213,94,0,.15)"; g.fillRect(X(s[0]), T, Math.max(1, X(s[1]) - X(s[0])), H - T - B); }
  for (const h of opts.lines || []) {
    g.strokeStyle = h.color || "#c00"; g.setLineDash([4, 3]); g.beginPath(); g.moveTo(L, Y(h.y)); g.lineTo(W - R, Y(h.y)); g.stroke(); g.setLineDash([]);
  }
  ys.forEach((y, k) => {
    g.strokeStyle = y.color || COLORS[k % 4]; g.lineWidth = 1.4; g.beginPath(); let on = false;
    y.v.forEach((v, i) => { if (v === null || !isFinite(v)) { on = false; return; } if (on) g.lineTo(X(t[i]), Y(v)); else { g.moveTo(X(t[i]), Y(v)); on = true; } });
    g.stroke(); g.lineWidth = 1;
  });
  const k = +$("t").value; if (!opts.noCursor && t[k] !== undefined) { g.strokeStyle = "#000"; g.beginPath(); g.moveTo(X(t[k]), T); g.lineTo(X(t[k]), H - B); g.stroke(); }
  // The legend, top right inside the frame, on white so that no curve hides it.
  const legend = opts.legend || [];
  if (legend.length) {
    g.font = "10px sans-serif";
    const w = legend.reduce((n, [name]) => n + g.measureText(name).width + 22, 4);
    const x0 = W - R - w - 2, y0 = T + 2;
    g.fillStyle = "rgba(255,255,255,.9)"; g.fillRect(x0, y0, w, 14); g.strokeStyle = "#ccc"; g.strokeRect(x0, y0, w, 14);
    let x = x0 + 4;
    for (const [name, color, dashed] of legend) {
      g.strokeStyle = color; g.lineWidth = 2; if (dashed) g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(x, y0 + 7); g.lineTo(x + 14, y0 + 7); g.stroke(); g.setLineDash([]); g.lineWidth = 1;
      g.fillStyle = "#222"; g.fillText(name, x + 17, y0 + 11); x += g.measureText(name).width + 22;
    }
  }
  c.dataset.legend = legend.map(([name]) => name).join(", ");
}
const LIMBS = [0, 1, 2, 3].map((i) => [`limb ${i + 1}`, COLORS[i]]);
function plots(a) {
  const s = a.series, L = a.limits, t = s.t;
  const limb = (arr, i) => arr.map((r) => (r === null ? null : r[i]));
  const spans = (a.near_singular || []).map((n) => [n.t_start, n.t_end]);
  // The floors are the robot's own near-singular criterion (the answer's), not the paper's.
  const lab = L.lab_criterion || { min_abs_det: 0, min_ots_deg: 0 };
  const floor = "#b26a00";
  plot("p-det", `det Φx${lab.min_abs_det > 0 ? ` (the robot's near-singular floor ±${lab.min_abs_det} dashed)` : ""}`, t, [{ v: s.det, color: "#0072b2" }],
    { lines: [{ y: 0, color: "#000" }].concat(lab.min_abs_det > 0 ? [{ y: lab.min_abs_det, color: floor }, { y: -lab.min_abs_det, color: floor }] : []), spans });
  plot("p-ots", `smallest OTS angle (°)${lab.min_ots_deg > 0 ? `, the robot's floor ${lab.min_ots_deg}°` : ", no OTS floor on this robot"}`, t, [{ v: s.ots_deg }],
    { lines: lab.min_ots_deg > 0 ? [{ y: lab.min_ots_deg, color: floor }] : [], spans });
  plot("p-q", "actuator lengths (m), stroke ends dashed", t, [0, 1, 2, 3].map((i) => ({ v: limb(s.lengths_m, i) })),
    { lines: L.min_length_m.map((y, i) => ({ y, color: COLORS[i] })).concat(L.max_length_m.map((y, i) => ({ y, color: COLORS[i] }))), legend: LIMBS });
  plot("p-ang", "joint angles (°), limits dashed", t, [0, 1, 2, 3].map((i) => ({ v: limb(s.joint_angles_deg, i) })),
    { lines: L.max_joint_angle_deg.map((y, i) => ({ y, color: COLORS[i] })), legend: LIMBS });
  const cap = info.robots.find((r) => r.name === robotName()).capacity_n;
  // A capacity far above every force of its limb (limb 4's 1233 N on the lab's robots) would
  // squash the curves: drawn only when the limb comes within half of it, and named otherwise.
  const peak = [0, 1, 2, 3].map((i) => Math.max(0, ...limb(s.forces_N, i).filter((v) => v !== null && isFinite(v)).map(Math.abs)));
  const drawn = cap ? [0, 1, 2, 3].filter((i) => i < 3 || peak[i] > cap[i] / 2) : [];
  const off = cap ? [0, 1, 2, 3].filter((i) => !drawn.includes(i)).map((i) => `limb ${i + 1}'s ${cap[i].toFixed(0)} N off the scale`) : [];
  plot("p-f", "actuator forces (N)" + (cap ? `, capacity ± dashed${off.length ? ` (${off.join(", ")})` : ""}` : ""), t, [0, 1, 2, 3].map((i) => ({ v: limb(s.forces_N, i) })),
    { lines: drawn.map((i) => ({ y: cap[i], color: COLORS[i] })).concat(drawn.map((i) => ({ y: -cap[i], color: COLORS[i] }))), legend: LIMBS });
  // A prescription's knee and hip angles (the generated samples, their own time grid).
  const leg = $("exercise").value === "__rx" && rxSamples;
  $("p-leg").hidden = !leg;
  if (leg) plot("p-leg", "the patient's knee and hip flexion (°)", rxSamples.t, [{ v: rxSamples.knee_deg, color: "#0072b2" }, { v: rxSamples.hip_deg, color: "#d55e00" }],
    { noCursor: true, legend: [["knee", "#0072b2"], ["hip", "#d55e00"]] });
}
// A recorded session (`POST /api/session`): the core's figures as text, four plots against time.
async function readSession(body, label) {
  $("session-summary").textContent = `${label}: reading…`;
  try { showSession(await post("session", Object.assign({ model: model(), traces: true }, body))); }
  catch (e) { $("session-summary").textContent = `session ${label}: ${e.message}`; $("session-plots").hidden = true; }
}
// The values of [t, v] pairs at each of `t` (the latest at or before it).
function onto(t, pairs) {
  const out = []; let k = 0;
  for (const x of t) { while (k + 1 < pairs.length && pairs[k + 1][0] <= x) k++; out.push(pairs.length && pairs[k][0] <= x ? pairs[k][1] : null); }
  return out;
}
function showSession(a) {
  const mm = (v) => v.map((x) => fix(x * 1000, 2)).join(" / ");
  const lines = [`${a.dir}: ${fix(a.duration_s, 2)} s, robot ${a.robot}, layout ${a.layout}`];
  if (a.fk) lines.push(`forward kinematics of the encoders: det Φx changes sign ${a.fk.mode_changes} time(s)` +
    (a.fk.max_residual_m !== undefined ? `; against the controller's poses ≤ ${fix(a.fk.max_residual_m * 1000, 4)} mm` : ""));
  const g = a.singularity;
  if (g) {
    lines.push(`singularity: min |det Φx| ${fix(g.min_abs_det, 4)} at ${fix(g.t_min_abs_det, 2)} s, min OTS ${fix(g.min_ots_deg, 2)}° at ${fix(g.t_min_ots, 2)} s; near singular for ${fix(g.near_singular_s, 2)} s`);
    if (g.at_mocap) lines.push(`at the motion-capture poses (where the controller computes its own): min |det Φx| ${fix(g.at_mocap.min_abs_det, 4)}, min OTS ${fix(g.at_mocap.min_ots_deg, 2)}°, det Φx changes sign ${g.at_mocap.det_sign_changes} time(s)`);
  }
  if (a.tracking) lines.push(`tracking (${a.tracking.reference} − measured), rms per limb: ${mm(a.tracking.rms_error_m)} mm; measured ${fix(a.tracking.lag_s, 3)} s behind`);
  if (a.mocap) lines.push(`IK(mocap pose) − measured, rms per limb: ${mm(a.mocap.ik_rms_m)} mm`);
  if (a.evader) lines.push(`evader: the reference modified for ${fix(a.evader.modified_s, 2)} s, by up to ${mm(a.evader.max_change_m)} mm`);
  const f = a.forces;
  if (f) lines.push(`forces: max |F| ${f.max_abs_N.map((v) => fix(v, 1)).join(" / ")} N` +
    (f.headroom_N ? `, headroom ${f.headroom_N.map((v) => fix(v, 1)).join(" / ")} N` : "") +
    (f.saturated ? `; at the ±${f.clamp_v} V clamp for ${fix(f.saturated_s, 2)} s` : `; never at the ±${f.clamp_v} V clamp`));
  for (const n of a.notes) lines.push(`note: ${n}`);
  const box = $("session-summary"); box.textContent = "";
  lines.forEach((l, k) => { if (k) box.appendChild(document.createElement("br")); box.appendChild(document.createTextNode(l)); });
  const tr = a.traces; $("session-plots").hidden = !tr;
  if (!tr) return;
  const spans = a.evader ? a.evader.intervals : [];
  if (g && tr.fk_t.length) {
    const c = g.criterion;
    plot("s-det", "det Φx: encoders' FK (blue), controller's log (orange); floor dashed", tr.fk_t,
      [{ v: tr.det, color: COLORS[0] }, { v: onto(tr.fk_t, tr.controller_det), color: COLORS[1] }],
      { lines: [{ y: 0, color: "#000" }, { y: c.min_abs_det, color: "#b26a00" }, { y: -c.min_abs_det, color: "#b26a00" }], spans, noCursor: true });
    plot("s-ots", `smallest OTS angle (°): encoders' FK (blue), controller's (orange)${c.min_ots_deg > 0 ? `; floor ${fix(c.min_ots_deg, 2)}°` : ""}`, tr.fk_t,
      [{ v: tr.ots_deg, color: COLORS[0] }, { v: onto(tr.fk_t, tr.controller_ots_deg), color: COLORS[1] }],
      { lines: c.min_ots_deg > 0 ? [{ y: c.min_ots_deg, color: "#b26a00" }] : [], spans, noCursor: true });
  }
  const limbs = (rows, scale) => [1, 2, 3, 4].map((i) => ({ v: rows.map((r) => r[i] * scale) }));
  if (tr.tracking_error.length) plot("s-track", "reference − measured lengths (mm), limbs 1-4", tr.tracking_error.map((r) => r[0]),
    limbs(tr.tracking_error, 1000), { spans, noCursor: true });
  if (tr.force.length) {
    const cap = f && f.capacity_N ? f.capacity_N.slice(0, 3) : [];
    plot("s-force", "commanded forces (N), limbs 1-4" + (cap.length ? "; capacity of limbs 1-3 dashed" : ""), tr.force.map((r) => r[0]),
      limbs(tr.force, 1), { lines: cap.map((y, i) => ({ y, color: COLORS[i] })).concat(cap.map((y, i) => ({ y: -y, color: COLORS[i] }))), noCursor: true });
  }
}
function view(id, s, k, ax) {
  const c = $(id), g = c.getContext("2d"), W = c.width, H = c.height;
  g.clearRect(0, 0, W, H);
  const A = s.base_anchors, P = s.platform_points[k];
  const pts = A.concat(P), xs = pts.map((p) => p[0]), ys = pts.map((p) => p[ax]);
  const span = Math.max(Math.max(...xs) - Math.min(...xs), Math.max(...ys) - Math.min(...ys), 0.3) * 1.25;
  const cx = (Math.max(...xs) + Math.min(...xs)) / 2, cy = (Math.max(...ys) + Math.min(...ys)) / 2;
  const X = (p) => W / 2 + (p[0] - cx) / span * W, Y = (p) => H / 2 - (p[ax] - cy) / span * H;
  g.strokeStyle = "#bbb"; g.beginPath(); [0, 1, 3, 2].forEach((i, j) => { j ? g.lineTo(X(A[i]), Y(A[i])) : g.moveTo(X(A[i]), Y(A[i])); }); g.closePath(); g.stroke();
  g.fillStyle = "rgba(0,114,178,.12)"; g.strokeStyle = "#0072b2"; g.beginPath();
  [0, 1, 2].forEach((i, j) => { j ? g.lineTo(X(P[i]), Y(P[i])) : g.moveTo(X(P[i]), Y(P[i])); }); g.closePath(); g.fill(); g.stroke();
  for (let i = 0; i < 4; i++) {
    g.strokeStyle = COLORS[i]; g.lineWidth = 3; g.beginPath(); g.moveTo(X(A[i]), Y(A[i])); g.lineTo(X(P[i]), Y(P[i])); g.stroke(); g.lineWidth = 1;
    g.fillStyle = "#222"; g.fillRect(X(A[i]) - 2, Y(A[i]) - 2, 4, 4); g.fillText(String(i + 1), X(A[i]) + 4, Y(A[i]) - 4);
  }
}
function scrub() {
  const a = answer; if (!a) return;
  const s = a.series, k = Math.min(+$("t").value, s.t.length - 1);
  $("now").textContent = `t = ${s.t[k].toFixed(2)} s`;
  $("det-now").textContent = s.det[k].toFixed(6);
  $("ots-now").textContent = s.ots_deg[k].toFixed(3);
  $("q-now").textContent = s.lengths_m[k].map((v) => v.toFixed(4)).join(", ");
  $("f-now").textContent = s.forces_N[k] ? s.forces_N[k].map((v) => v.toFixed(1)).join(", ") : "none (singular)";
  view("top", s, k, 1); view("side", s, k, 2);
  plots(a);
}

// Long jobs: server-sent events over a streamed POST; aborting the fetch stops the work.
async function runJob(question, body, onAnswer) {
  if (job) return;
  const ctl = new AbortController(); job = ctl;
  $("cancel").disabled = false; $("job").textContent = `${question}…`; $("job-note").textContent = ""; $("progress").value = 0;
  try {
    const r = await fetch(`/api/${question}?stream=1`, { method: "POST", headers: JSON_HEADERS, body: JSON.stringify(body), signal: ctl.signal });
    if (!r.ok) { const j = await r.json(); throw new Error(errorText(j)); }
    const reader = r.body.getReader(), dec = new TextDecoder(); let buf = "";
    for (;;) {
      const { value, done } = await reader.read(); if (done) break;
      buf += dec.decode(value, { stream: true });
      let cut;
      while ((cut = buf.indexOf("\n\n")) >= 0) {
        const block = buf.slice(0, cut); buf = buf.slice(cut + 2);
        const ev = (block.match(/^event: (.*)$/m) || [])[1], data = (block.match(/^data: (.*)$/m) || [])[1];
        if (ev === "progress") { const p = JSON.parse(data); if (p.total) { $("progress").max = p.total; $("progress").value = p.done; } $("job").textContent = `${question}${p.stage ? " (" + p.stage + ")" : ""}: ${p.done}${p.total ? "/" + p.total : ""}`; }
        else if (ev === "note") { $("job-note").textContent = JSON.parse(data).note; }
        else if (ev === "answer") { onAnswer(JSON.parse(data)); }
        else if (ev === "error") { $("job").textContent = `${question}: ${errorText(JSON.parse(data))}`; }
        else if (ev === "cancelled") { $("job").textContent = `${question}: cancelled`; }
      }
    }
  } catch (e) {
    $("job").textContent = ctl.signal.aborted ? `${question}: cancelled` : `${question}: ${e.message}`;
  } finally { job = null; $("cancel").disabled = true; }
}
// A layout equal to one of the robot's presets (to the shown precision) is named so: the
// check, the report and the controller files then carry the configuration's name.
function presetOf(g) {
  const r = info.robots.find((x) => x.name === robotName());
  const hit = r && r.layouts.find(([, p]) => p.every((x, k) => Math.abs(x - g[k]) <= (VARS[k][1] === "mm" ? 1e-6 : 1e-5)));
  return hit ? hit[0] : "";
}
function useLayout(g, label) { setValues(g); $("preset").value = presetOf(values()); recheck(); $("job").textContent += ` → ${label}`; }

// The prescription panel: the core's `patient` question (a patient from height), then its
// `exercise` question (made, seated with seat auto, checked on the layout or on the holes); the
// exercise then runs through every question of the page as `{prescription}`.
const num = (id) => parseFloat($(id).value);
function rxAngleNames() {
  const tr = $("rx-kind").value === "tibial-rotation";
  $("rx-angle-name").textContent = tr ? "tibial rotation" : "knee flexion";
  $("rx-knee-row").hidden = !tr;
}
async function rxPatient() {
  if (rxPatientFile) return rxPatientFile;
  const body = { robot: robotSpec(), height_m: num("rx-height"), side: $("rx-side").value };
  if ($("rx-mass").value !== "") body.mass_kg = num("rx-mass");
  return (await post("patient", body)).patient;
}
function rxOf(patient, withEnd) {
  const kind = $("rx-kind").value;
  // A hip height given moves the patient's hip (the seat's height as set by hand).
  if ($("rx-hip").value !== "") patient = Object.assign({}, patient, { hip_m: [patient.hip_m[0], num("rx-hip")] });
  const p = { kind, from_deg: num("rx-from"), hold_s: num("rx-hold"), reps: parseInt($("rx-reps").value, 10), patient };
  if ($("rx-duration").value !== "") p.duration_s = num("rx-duration"); else p.speed_deg_s = num("rx-speed");
  if (withEnd) p.to_deg = num("rx-to");
  if (kind === "tibial-rotation") p.knee_deg = num("rx-knee");
  return p;
}
// On the layout of the page, or on every layout of the holes.
function rxWhere() { return $("rx-holes").checked ? { model: { robot: robotSpec() }, catalogue: catalogueSpec() } : { model: model() }; }
function rxLoad(patient) { return patient.mass ? undefined : { force_N: [num("fx") || 0, 0, num("fz") || 0] }; }
function rxSeat() { return $("rx-seat").value === "auto" ? { auto: true } : undefined; }
function seatText(seat, hip) {
  if (seat.least_share == null) return `seat: none of the ${seat.tried} seat positions runs it (the patient's hip kept)`;
  const mm = (seat.hip_m[1] - seat.patient_hip_m[1]) * 1000;
  return `seat: hip at ${hip[1].toFixed(3)} m (${Math.abs(mm) < 0.5 ? "as the patient's" : (mm > 0 ? "+" : "") + mm.toFixed(0) + " mm"})` +
    `${seat.hip_deg != null ? `, thigh held at ${seat.hip_deg.toFixed(1)}°` : ""}; ${seat.running} of ${seat.tried} seat positions run it`;
}
async function rxMake() {
  const st = $("rx-status"); st.textContent = "making the exercise…"; $("rx-use").hidden = true;
  try {
    const patient = await rxPatient();
    const a = await post("exercise", Object.assign({ prescription: rxOf(patient, true), check: true, load: rxLoad(patient), limits: limits(), seat: rxSeat() }, rxWhere()));
    rxPrescription = a.prescription; rxSamples = a.samples;
    let opt = [...$("exercise").options].find((o) => o.value === "__rx");
    if (!opt) { opt = new Option("", "__rx"); $("exercise").add(opt); }
    opt.text = `${a.name}: ${a.prescription.from_deg}° → ${a.prescription.to_deg}° (${a.derived.duration_s.toFixed(0)} s)`; opt.title = a.description;
    $("exercise").value = "__rx";
    const lines = [a.description];
    if (a.seat) lines.push(seatText(a.seat, a.seat.hip_m));
    if (a.on_holes) lines.push(a.on_holes.layout ? `on the holes: layout ${a.on_holes.layout}` : `on the holes: ${a.on_holes.reason}`);
    st.textContent = lines.join(" · ");
    if (a.on_holes && a.on_holes.layout && a.check) { setValues(a.check.geometry); $("preset").value = presetOf(values()); }
    recheck();
  } catch (e) { st.textContent = `prescription: ${e.message}`; }
}
async function rxReachRun() {
  let patient;
  try { patient = await rxPatient(); } catch (e) { $("rx-status").textContent = `prescription: ${e.message}`; return; }
  const p = rxOf(patient, false);
  // A tibial rotation goes either way: towards the side of "to".
  if (p.kind === "tibial-rotation") p.to_deg = num("rx-to") >= p.from_deg ? 45 : -45;
  $("rx-status").textContent = "how far: trying end angles…";
  runJob("reach", Object.assign({ prescription: p, load: rxLoad(patient), limits: limits(), seat: rxSeat() }, rxWhere()), (r) => {
    rxReach = r;
    const what = r.reach_deg == null ? `not even one step from ${r.from_deg}° runs`
      : `reaches ${r.reach_deg.toFixed(2)}° from ${r.from_deg}°${r.layout ? ` on layout ${r.layout}` : ""}${r.seat ? "; " + seatText(r.seat, r.hip_m) : ""}`;
    const stop = r.reason ? `; what stops it${r.fails_at_deg != null ? ` at ${r.fails_at_deg.toFixed(2)}°` : ""}: ${r.reason}` : r.reach_deg != null ? "; the whole range runs" : "";
    $("rx-status").textContent = `how far: ${what}${stop}`;
    $("rx-use").hidden = r.reach_deg == null;
    $("job").textContent = `reach: ${r.reach_deg == null ? "none" : r.reach_deg.toFixed(2) + "°"}`;
  });
}
// The reach as the prescription's end, rounded towards the start (the reach itself runs).
function rxUseReach() {
  const r = rxReach; if (!r || r.reach_deg == null) return;
  const towardsStart = r.limit_deg < r.from_deg ? Math.ceil(r.reach_deg * 100) / 100 : Math.floor(r.reach_deg * 100) / 100;
  $("rx-to").value = towardsStart;
  rxMake();
}

// Play the exercise in real time from the slider's instant: the slider follows the clock.
let playing = null;
function play() {
  if (playing) { cancelAnimationFrame(playing); playing = null; $("play").textContent = "▶ play"; return; }
  if (!answer || !answer.series) return;
  const t = answer.series.t, n = t.length;
  if (+$("t").value >= n - 1) $("t").value = 0;
  const t0 = t[+$("t").value], start = performance.now();
  $("play").textContent = "❚❚ pause";
  const step = (now) => {
    const target = t0 + (now - start) / 1000;
    let k = +$("t").value; while (k < n - 1 && t[k + 1] <= target) k++;
    $("t").value = k; scrub();
    if (k >= n - 1) { playing = null; $("play").textContent = "▶ play"; return; }
    playing = requestAnimationFrame(step);
  };
  playing = requestAnimationFrame(step);
}

async function init() {
  info = await (await fetch("/api/info")).json();
  for (const r of info.robots) $("robot").add(new Option(r.name, r.name));
  // The glossary is the reports' (one list, served with the info).
  for (const [term, meaning] of info.glossary || []) {
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = term; dd.textContent = meaning; $("glossary").append(dt, dd);
  }
  // A robot with exercises of its own (the lab's upv-5p) offers those; the others the paper's.
  const exercises = () => {
    const r = info.robots.find((x) => x.name === robotName());
    const list = r && r.exercises && r.exercises.length ? r.exercises : info.exercises;
    const keep = $("exercise").value;
    for (const sel of [$("exercise"), $("session")]) for (const o of [...sel.options]) if (o.value !== "__file" && o.value !== "__rx") o.remove();
    for (const [n, d, T] of list) {
      const o = new Option(`${n} (${T.toFixed(0)} s)`, n); o.title = d; $("exercise").add(o);
      $("session").add(new Option(n, n));
    }
    if ([...$("exercise").options].some((o) => o.value === keep)) $("exercise").value = keep;
  };
  exercises();
  const vars = $("vars");
  VARS.forEach(([name, unit, lo, hi, words], k) => {
    const row = document.createElement("div"); row.className = "var";
    row.innerHTML = `<span>${words} <b>${name}</b> (${unit})</span><input type="range" data-k="${k}" min="${lo}" max="${hi}" step="${unit === "mm" ? 1 : 0.5}" aria-label="${words} ${name}">` +
      `<input type="number" data-k="${k}" step="${unit === "mm" ? 1 : 0.5}" title="${unit}">`;
    vars.appendChild(row);
  });
  for (const el of vars.querySelectorAll("input")) el.addEventListener("input", () => {
    for (const other of vars.querySelectorAll(`input[data-k="${el.dataset.k}"]`)) if (other !== el) other.value = el.value;
    $("preset").value = presetOf(values()); recheck();
  });
  const presets = () => {
    const r = info.robots.find((x) => x.name === robotName()); $("preset").innerHTML = "";
    $("preset").add(new Option("(custom)", ""));
    for (const [n] of r.layouts) $("preset").add(new Option(n, n));
    const start = r.layouts.find(([n]) => n === "cf1") || r.layouts[0];
    if (start) { $("preset").value = start[0]; setValues(start[1]); }
  };
  presets();
  $("ex-file").addEventListener("change", async () => {
    const several = $("ex-file").files.length > 1;
    const r = several ? await readLab($("ex-file")) : await readFile($("ex-file"), "trajectory"); if (!r) return;
    inlineExercise = r.trajectory;
    const label = `${several ? r.trajectory.name : $("ex-file").files[0].name} (${r.duration_s.toFixed(0)} s)`;
    for (const sel of [$("exercise"), $("session")]) {
      let opt = [...sel.options].find((o) => o.value === "__file");
      if (!opt) { opt = new Option("", "__file"); sel.add(opt); }
      opt.text = label;
    }
    if (r.summary) $("job").textContent = r.summary;
    $("exercise").value = "__file"; recheck();
  });
  $("cat-file").addEventListener("change", async () => {
    const r = await readFile($("cat-file"), "catalogue"); if (!r) return;
    fileCatalogue = r;
    let opt = [...$("catalogue").options].find((o) => o.value === "__file");
    if (!opt) { opt = new Option("", "__file"); $("catalogue").add(opt); }
    opt.text = `${r.name} (${r.layouts.toExponential(2)} layouts)`;
    $("catalogue").value = "__file"; $("job").textContent = `holes: ${$("cat-file").files[0].name}, ${r.layouts} layouts`;
    if ($("snap").checked) setupHoles();
  });
  $("catalogue").addEventListener("change", () => { if ($("snap").checked) setupHoles(); });
  $("session-files").addEventListener("change", async () => {
    const fs = [...$("session-files").files]; if (!fs.length) return;
    const rel = fs[0].webkitRelativePath || "";
    const name = rel.includes("/") ? rel.split("/")[0] : "session";
    const size = fs.reduce((n, f) => n + f.size, 0);
    if (size > info.max_body_bytes * 0.9) {
      $("session-summary").textContent = `session ${name}: ${(size / 1e6).toFixed(1)} MB of files is more than the server takes from a page (${(info.max_body_bytes / 1e6).toFixed(0)} MB): give its folder under the server's root, or use pkm session`;
      return;
    }
    const files = await Promise.all(fs.map(async (f) => ({ name: f.name, text: await f.text() })));
    readSession({ files, name }, name);
  });
  $("session-read").addEventListener("click", () => { const d = $("session-dir").value.trim(); if (d) readSession({ dir: d }, d); });
  $("robot-file").addEventListener("change", async () => {
    const r = await readFile($("robot-file"), "robot"); if (!r) return;
    const name = `${r.info.name} (file)`; r.info.name = name;
    inlineRobots[name] = r.robot;
    info.robots = info.robots.filter((x) => x.name !== name).concat([r.info]);
    if (![...$("robot").options].some((o) => o.value === name)) $("robot").add(new Option(name, name));
    $("robot").value = name; $("robot").dispatchEvent(new Event("change"));
  });
  $("robot").addEventListener("change", () => { presets(); exercises(); if ($("snap").checked) setupHoles(); else recheck(); });
  $("preset").addEventListener("change", () => {
    const r = info.robots.find((x) => x.name === robotName()); const p = r.layouts.find(([n]) => n === $("preset").value);
    if (p) { setValues(p[1]); recheck(); }
  });
  for (const id of ["exercise", "profile", "stroke", "angle", "fx", "fz", "tol_mm", "tol_deg"]) $(id).addEventListener("input", recheck);
  $("t").addEventListener("input", scrub);
  $("play").addEventListener("click", play);
  $("cancel").addEventListener("click", () => { if (job) job.abort(); });
  $("optimize").addEventListener("click", () => runJob("optimize",
    { model: { robot: robotSpec() }, exercise: exercise(), load: load(), limits: limits(), starts: Math.max(1, parseInt($("starts").value, 10) || 40) },
    (o) => { $("job").textContent = `optimize: ${o.verdict}, Σ F² = ${o.objective_N2.toExponential(3)} N²`; if (o.usable || o.feasible) useLayout(o.geometry, "loaded"); }));
  $("holes").addEventListener("click", () => runJob("holes",
    { model: { robot: robotSpec() }, catalogue: catalogueSpec(), exercises: [exercise()], load: load(), limits: limits() },
    (h) => { if (h.best) { $("job").textContent = `holes: ${h.best.configuration || "best layout"}, Σ F² = ${h.best.objective_N2.toExponential(3)} N²`; useLayout(h.best.geometry, "loaded"); } else $("job").textContent = "holes: no layout of the catalogue runs it"; }));
  $("suggest").addEventListener("click", () => runJob("holes",
    { model: { robot: robotSpec() }, catalogue: catalogueSpec(), exercises: [exercise()], load: load(), limits: limits(), suggest: true },
    (s) => {
      const name = exercise().name || "file", lay = s.layouts && Object.values(s.layouts)[0];
      const holes = (s.new_holes || []).map((h) => `${h.slot || ""} ${(h.radius_m * 1000).toFixed(0)} mm${h.angle_deg != null ? " " + h.angle_deg.toFixed(0) + "°" : ""}`);
      $("job").textContent = s.unserved && s.unserved.length ? "new holes: none within the grid serve it"
        : holes.length ? `new holes to bore: ${holes.join(", ")}` : "new holes: none needed (the bored holes serve it)";
      if (lay) useLayout(lay.geometry, "loaded");
    }));
  $("plan").addEventListener("click", () => {
    const chosen = [...$("session").selectedOptions].map((o) => o.value);
    const names = chosen.length ? chosen : [$("exercise").value];
    runJob("plan", { model: { robot: robotSpec() }, catalogue: catalogueSpec(), exercises: names.map(exerciseOf), load: load(), limits: limits() },
      (p) => {
        const box = $("plan-groups"); box.innerHTML = "";
        p.groups.forEach((g, i) => {
          const b = document.createElement("button"); b.className = "plan-group";
          b.textContent = `layout ${i + 1}${g.layout.configuration ? " (" + g.layout.configuration + ")" : ""}: ${g.exercises.join(", ")}`;
          b.title = "load this layout"; b.addEventListener("click", () => useLayout(g.geometry, `plan layout ${i + 1}`));
          box.appendChild(b);
        });
        $("job").textContent = `plan: ${p.groups.length} layout${p.groups.length === 1 ? "" : "s"} for ${p.exercises.length} exercise${p.exercises.length === 1 ? "" : "s"}` +
          (p.unserved.length ? `; no layout of the holes runs ${p.unserved.join(", ")}` : "");
        if (p.groups.length) useLayout(p.groups[0].geometry, "plan layout 1");
      });
  });
  $("certify").addEventListener("click", () => runJob("certify",
    { model: model(), exercise: exercise(), load: load(), limits: limits() },
    (c) => { $("job").textContent = c.certified ? `certified (${c.boxes} boxes)` : `not certified: ${certFailure(c.failures[0])}`; }));
  $("snap").addEventListener("change", () => {
    const on = $("snap").checked; $("hole-choices").hidden = !on;
    for (const el of document.querySelectorAll("#vars input")) el.disabled = on;
    if (on) setupHoles();
  });
  $("dl-export").addEventListener("click", async () => {
    try {
      const e = await post("export", { model: model(), exercise: exercise(), load: load(), limits: limits() });
      if (e.reason) { $("job").textContent = e.reason; return; }
      for (const [name, text] of Object.entries(e.files)) download(name, text);
      $("job").textContent = `controller files: ${Object.keys(e.files).join(", ")} (${e.rows} rows)`;
    } catch (err) { $("job").textContent = `export: ${err.message}`; }
  });
  $("dl-report").addEventListener("click", async () => {
    try {
      const r = await post("report", { model: model(), exercises: [exercise()], load: load(), limits: limits() });
      download("report.html", r.html); $("job").textContent = "report.html";
    } catch (err) { $("job").textContent = `report: ${err.message}`; }
  });
  for (const q of info.questions) $("ask-q").add(new Option(q, q));
  $("ask-q").value = "check";
  $("ask-q").addEventListener("change", () => askFields().catch((e) => { $("ask-verdict").textContent = e.message; }));
  $("ask-fill").addEventListener("click", async () => {
    const q = $("ask-q").value, s = await schemaOf(q);
    $("ask-body").value = JSON.stringify(fromForm(s.request.properties || {}, q), null, 1);
  });
  $("ask-run").addEventListener("click", askRun);
  $("dl-request").addEventListener("click", () => download("check_request.json", JSON.stringify(checkRequest(), null, 2)));
  $("dl-geometry").addEventListener("click", () => {
    const g = values(), names = ["R1_m", "R2_m", "R3_m", "R4_m", "beta2_deg", "beta3_deg", "r1_m", "r2_m", "r3_m", "alpha2_deg", "alpha3_deg"];
    const text = "# pkm layout: pkm --geometry-file geometry.toml …\n[anchors]\n" + g.map((v, k) => `${names[k]} = ${VARS[k][1] === "mm" ? +v.toFixed(6) : +(v * DEG).toFixed(6)}`).join("\n") + "\n";
    download("geometry.toml", text);
  });
  $("rx-kind").addEventListener("change", rxAngleNames);
  $("rx-make").addEventListener("click", rxMake);
  $("rx-reach").addEventListener("click", rxReachRun);
  $("rx-use").addEventListener("click", rxUseReach);
  $("rx-patient-file").addEventListener("change", async () => {
    const r = await readFile($("rx-patient-file"), "patient"); if (!r) return;
    rxPatientFile = r.patient;
    for (const id of ["rx-height", "rx-mass", "rx-side"]) { $(id).disabled = true; $(id).title = "the patient file's"; }
    $("rx-status").textContent = `patient: ${$("rx-patient-file").files[0].name} (hip at ${r.patient.hip_m[1].toFixed(3)} m)`;
  });
  const rx = readUrl(presets, exercises);
  recheck();
  if (rx) rxMake();
}
// The seven anchors of a hole catalogue and the numbers each sets: [radius index, angle index].
const SLOTS = [["base 1", 0, null], ["base 2", 1, 4], ["base 3", 2, 5], ["base 4", 3, null],
  ["mobile 1", 6, null], ["mobile 2", 7, 9], ["mobile 3", 8, 10]];
function holesOf() { return $("catalogue").value === "__file" ? fileCatalogue.holes : info.robots.find((r) => r.name === robotName()).holes; }
function setupHoles() {
  const box = $("hole-choices"); box.innerHTML = "";
  const g = values();
  holesOf().forEach((holes, s) => {
    const [name, ri, ai] = SLOTS[s];
    const row = document.createElement("div"); row.className = "row";
    const sel = document.createElement("select"); sel.dataset.slot = s;
    let best = 0, bestD = Infinity;
    holes.forEach((h, i) => {
      const label = `${(h.radius_m * 1000).toFixed(0)} mm` + (h.angle_deg != null ? `, ${h.angle_deg.toFixed(0)}°` : "");
      sel.add(new Option(label, i));
      const d = Math.abs(h.radius_m - g[ri]) + (ai != null ? Math.abs(h.angle_deg / DEG - g[ai]) : 0);
      if (d < bestD) { bestD = d; best = i; }
    });
    sel.value = best;
    sel.addEventListener("change", applyHoles);
    row.append(`${name} `, sel); box.appendChild(row);
  });
  applyHoles();
}
function applyHoles() {
  const g = values();
  for (const sel of document.querySelectorAll("#hole-choices select")) {
    const [, ri, ai] = SLOTS[+sel.dataset.slot], h = holesOf()[+sel.dataset.slot][+sel.value];
    g[ri] = h.radius_m; if (ai != null) g[ai] = h.angle_deg / DEG;
  }
  setValues(g); recheck();
}
function download(name, text) {
  const a = document.createElement("a"); a.href = URL.createObjectURL(new Blob([text], { type: "text/plain" })); a.download = name; a.click();
}
init();
