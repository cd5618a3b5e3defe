// The trackplan viewer's script: fills the choices from /api/maps, shows the chosen map from
// /api/map, turns presses and drags on it into start and goal poses, and plans through
// /api/plan. The pictures come drawn from the server (the same drawing code as `plan --svg`);
// this script only places them and draws the pose being dragged. The page's address holds
// the request's keys, so loading a link plans it.
"use strict";

// The request keys the page's address and /api/plan share.
const KEYS = ["map", "vehicle", "model", "mode", "start", "goal", "budget_ms"];
// A drag shorter than this (px) keeps the pose's heading at 0 rad.
const MIN_DRAG_PX = 6;
const $ = (id) => document.getElementById(id);
const SVG_NS = "http://www.w3.org/2000/svg";

// Where the shown picture puts the world: the server's PlotFrame.
let frame = null;
// The press being dragged: its world point and which pose it sets.
let press = null;

function setState(name) {
  document.body.dataset.state = name;
}

function say(text) {
  $("status").textContent = text;
}

// A JSON answer, or its `error` object thrown.
async function getJSON(url) {
  const response = await fetch(url);
  let body;
  try {
    body = await response.json();
  } catch (e) {
    throw { reason: "bad_answer", message: `HTTP ${response.status} without JSON`, field: null };
  }
  if (!response.ok) {
    throw body.error;
  }
  return body;
}

function fillSelect(id, values, label) {
  const select = $(id);
  select.replaceChildren();
  for (const value of values) {
    const option = document.createElement("option");
    option.value = label ? value.id : value;
    option.textContent = label ? label(value) : value;
    select.append(option);
  }
}

// The request the form describes, as query keys (empty fields left out).
function formQuery() {
  const query = new URLSearchParams();
  for (const key of KEYS) {
    const value = $(key).value.trim();
    if (value !== "") {
      query.set(key, value);
    }
  }
  return query;
}

function markInvalid(field) {
  for (const key of KEYS) {
    $(key).removeAttribute("aria-invalid");
  }
  if (field && KEYS.includes(field)) {
    $(field).setAttribute("aria-invalid", "true");
  }
}

function showError(error) {
  setState("error");
  markInvalid(error.field);
  const field = error.field ? ` [${error.field}]` : "";
  say(`${error.reason}${field}: ${error.message}`);
}

// Shows a drawn picture and remembers where it puts the world.
function showPicture(svg, newFrame) {
  $("map-svg").innerHTML = svg;
  frame = newFrame;
  const overlay = $("overlay");
  overlay.setAttribute("width", frame.width_px);
  overlay.setAttribute("height", frame.height_px);
  overlay.setAttribute("viewBox", `0 0 ${frame.width_px} ${frame.height_px}`);
  overlay.replaceChildren();
}

async function showMap() {
  const query = new URLSearchParams({ map: $("map").value, vehicle: $("vehicle").value });
  const answer = await getJSON(`/api/map?${query}`);
  showPicture(answer.svg, answer.frame);
  $("profile-view").replaceChildren();
  $("stats").replaceChildren();
}

function stat(id, label, value, text) {
  const span = document.createElement("span");
  span.id = id;
  if (value !== null && value !== undefined) {
    span.dataset.value = String(value);
  }
  span.textContent = `${label} ${text}`;
  return span;
}

function showStats(s) {
  const length = stat("length", "length", s.length_m, `${s.length_m.toFixed(2)} m`);
  length.dataset.lengthM = String(s.length_m);
  const time = s.duration_s === null ? "none (already at the goal)" : `${s.duration_s.toFixed(2)} s`;
  $("stats").replaceChildren(
    length,
    stat("duration", "time", s.duration_s, time),
    stat("clearance", "min clearance", s.min_clearance_m, `${s.min_clearance_m.toFixed(3)} m`),
    stat("cusps", "cusps", s.cusps, String(s.cusps)),
    stat("planning", "planned in", s.planning_ms, `${s.planning_ms.toFixed(1)} ms`),
  );
}

async function plan() {
  const query = formQuery();
  history.replaceState(null, "", `?${query}`);
  setState("planning");
  markInvalid(null);
  say("planning ...");
  const answer = await getJSON(`/api/plan?${query}`);
  showPicture(answer.svg, answer.frame);
  showStats(answer.stats);
  $("profile-view").innerHTML = answer.profile_svg || "";
  say(`planned on ${answer.map.id} (version ${answer.map.version}) for ${answer.vehicle.id}, ${answer.model} model`);
  setState("done");
}

// The picture's pixel under a pointer event, and the world point there.
function pointerWorld(event) {
  const rect = $("overlay").getBoundingClientRect();
  const px = ((event.clientX - rect.left) * frame.width_px) / rect.width;
  const py = ((event.clientY - rect.top) * frame.height_px) / rect.height;
  const u = (px - frame.left_px) / frame.plot_width_px;
  const v = (py - frame.top_px) / frame.plot_height_px;
  return {
    px, py,
    x: frame.x_min + u * (frame.x_max - frame.x_min),
    y: frame.y_max - v * (frame.y_max - frame.y_min),
  };
}

function drawArrow(from, to, colour) {
  const overlay = $("overlay");
  overlay.replaceChildren();
  const dot = document.createElementNS(SVG_NS, "circle");
  dot.setAttribute("cx", from.px);
  dot.setAttribute("cy", from.py);
  dot.setAttribute("r", 5);
  dot.setAttribute("fill", colour);
  const line = document.createElementNS(SVG_NS, "line");
  line.setAttribute("x1", from.px);
  line.setAttribute("y1", from.py);
  line.setAttribute("x2", to.px);
  line.setAttribute("y2", to.py);
  line.setAttribute("stroke", colour);
  line.setAttribute("stroke-width", 3);
  overlay.append(dot, line);
}

function onPress(event) {
  if (!frame) {
    return;
  }
  event.preventDefault();
  const at = pointerWorld(event);
  press = { at, which: $("next").value };
  $("overlay").setPointerCapture(event.pointerId);
  drawArrow(at, at, press.which === "start" ? "#2ca02c" : "#d62728");
}

function onDrag(event) {
  if (press) {
    drawArrow(press.at, pointerWorld(event), press.which === "start" ? "#2ca02c" : "#d62728");
  }
}

async function onRelease(event) {
  if (!press) {
    return;
  }
  const { at, which } = press;
  press = null;
  const to = pointerWorld(event);
  const dragged = Math.hypot(to.px - at.px, to.py - at.py) >= MIN_DRAG_PX;
  const yaw = dragged ? Math.atan2(to.y - at.y, to.x - at.x) : 0;
  $(which).value = `${at.x.toFixed(2)},${at.y.toFixed(2)},${yaw.toFixed(4)}`;
  $("next").value = which === "start" ? "goal" : "start";
  if ($("start").value && $("goal").value) {
    await run(plan);
  }
}

// Runs a step, showing its error instead of throwing it.
async function run(step) {
  try {
    await step();
  } catch (error) {
    showError(error && error.reason ? error : { reason: "page_error", message: String(error), field: null });
  }
}

async function start() {
  const catalogue = await getJSON("/api/maps");
  fillSelect("map", catalogue.maps, (m) => `${m.id} (${m.width_m.toFixed(1)} m x ${m.height_m.toFixed(1)} m)`);
  fillSelect("vehicle", catalogue.vehicles, (v) => `${v.id}: ${v.name}`);
  fillSelect("model", catalogue.models);
  fillSelect("mode", catalogue.modes);
  $("budget_ms").placeholder = String(catalogue.default_budget_ms);
  const asked = new URLSearchParams(location.search);
  for (const key of KEYS) {
    if (asked.has(key)) {
      const select = $(key);
      if (select.tagName === "SELECT" && ![...select.options].some((o) => o.value === asked.get(key))) {
        // Kept, so the server names what is wrong with it.
        const option = document.createElement("option");
        option.value = option.textContent = asked.get(key);
        select.append(option);
      }
      select.value = asked.get(key);
    }
  }
  $("map").addEventListener("change", () => run(showMap));
  $("vehicle").addEventListener("change", () => run(showMap));
  $("request").addEventListener("submit", (event) => {
    event.preventDefault();
    run(plan);
  });
  const overlay = $("overlay");
  overlay.addEventListener("pointerdown", onPress);
  overlay.addEventListener("pointermove", onDrag);
  overlay.addEventListener("pointerup", (event) => run(() => onRelease(event)));
  if (asked.has("start") && asked.has("goal")) {
    await plan();
  } else {
    await showMap();
    say("press and drag on the map to set the start");
    setState("ready");
  }
}

run(start);
