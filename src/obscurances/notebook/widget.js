// The notebook viewer's front end (anywidget ESM): shows the frames the kernel renders, turns
// drags in the image into orbit / pan / zoom messages, and draws the settings' controls from the
// descriptions the kernel sends (notebook/form.py). It renders nothing itself.
//
// Messages to the kernel: {kind: "orbit" | "pan", dx, dy} (image pixels, y down),
// {kind: "zoom", steps}, {kind: "set", key, value}, {kind: "mode", key}, {kind: "frame_all"}.
// Drags are summed and sent at most once per animation frame; the kernel renders the newest
// state only, so a slow frame never queues others behind it.

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
}

// A slider's position (0 .. STEPS) and a value, linearly or logarithmically over [min, max];
// a count is a whole number; with c.zero a logarithmic slider's first position is 0 itself.
const STEPS = 1000;
const isLog = (c) => c.widget === "log_slider" || c.widget === "length";
function toValue(c, pos) {
  const t = pos / STEPS;
  let v;
  if (isLog(c)) v = c.zero && pos === 0 ? 0 : c.min * Math.pow(c.max / c.min, t);
  else v = c.min + t * (c.max - c.min);
  return c.kind === "count" ? Math.round(v) : v;
}
function toPos(c, v) {
  let pos;
  if (isLog(c)) pos = v <= 0 ? 0 : (STEPS * Math.log(v / c.min)) / Math.log(c.max / c.min);
  else pos = (STEPS * (v - c.min)) / (c.max - c.min);
  return Math.min(STEPS, Math.max(0, Math.round(pos)));
}
function fmt(v) {
  if (v === null || v === undefined) return "unset";
  if (typeof v === "number") return Number(v.toPrecision(4)).toString();
  if (Array.isArray(v)) return v.map(fmt).join(", ");
  return String(v);
}

function control(c, send) {
  // One setting: a labelled input of its widget kind, the tooltip its description.
  const row = el("div", { class: "sso-row", title: c.tip, "data-key": c.key });
  const label = el("label", { text: c.label });
  const out = el("span", { class: "sso-value" });
  let input;
  let set = () => {};
  if (c.widget === "checkbox") {
    input = el("input", { type: "checkbox" });
    input.addEventListener("change", () => send(c.key, input.checked));
    set = (v) => (input.checked = !!v);
  } else if (c.widget === "combo") {
    input = el("select");
    for (const name of c.choices) input.append(el("option", { value: name, text: name }));
    input.addEventListener("change", () => send(c.key, input.value));
    set = (v) => (input.value = v);
  } else if (c.widget === "input") {
    input = el("input", { type: "number", step: "1" });
    input.addEventListener("change", () => send(c.key, Number(input.value)));
    set = (v) => (input.value = v);
  } else if (c.widget === "colour" || c.widget === "direction") {
    input = el("span", { class: "sso-vector" });
    const parts = [0, 1, 2].map(() => el("input", { type: "number", step: "0.05" }));
    for (const p of parts) {
      input.append(p);
      p.addEventListener("change", () => send(c.key, parts.map((q) => Number(q.value))));
    }
    set = (v) => parts.forEach((p, i) => (p.value = v[i]));
  } else {
    // slider, log_slider, strength (0 = off) and length (unset = null) share a range input
    input = el("input", { type: "range", min: "0", max: String(STEPS), step: "1" });
    let on = null;
    if (c.widget === "strength" || c.widget === "length") {
      on = el("input", { type: "checkbox", title: c.widget === "length" ? "set" : "on" });
      row.append(on);
    }
    const off = c.widget === "length" ? null : 0; // unset, or a strength switched off
    const value = () => (on && !on.checked ? off : toValue(c, Number(input.value)));
    input.addEventListener("input", () => {
      out.textContent = fmt(value());
      send(c.key, value());
    });
    if (on) on.addEventListener("change", () => send(c.key, value()));
    set = (v) => {
      const unset = v === null || (c.widget === "strength" && v === 0);
      if (on) on.checked = !unset;
      if (!unset) input.value = String(toPos(c, v));
      else if (c.start !== undefined && c.start !== null) input.value = String(toPos(c, c.start));
      input.disabled = unset && !!on;
      out.textContent = fmt(v);
    };
  }
  input.classList.add("sso-input");
  row.prepend(label);
  row.append(input, out);
  return { row, set, input };
}

function frames(model, root, img, readout) {
  // The newest frame on screen; data-received / data-shown say which (the browser test waits).
  let url = null;
  function showFrame() {
    const data = model.get("frame");
    if (!data || !data.byteLength) return;
    const version = model.get("frame_version");
    root.dataset.received = String(version);
    const next = URL.createObjectURL(new Blob([data], { type: "image/png" }));
    img.onload = () => {
      img.dataset.shown = String(version);
      if (url) URL.revokeObjectURL(url);
      url = next;
    };
    img.src = next;
  }
  function showReadout() {
    const r = model.get("readout") || {};
    const passes = Object.entries(r.passes_ms || {}).map(([k, v]) => `${k} ${v.toFixed(1)}`);
    const lines = [];
    if (r.frame_ms !== undefined) {
      const sso = `SSO passes ${r.sso_ms.toFixed(1)} ms`;
      lines.push(`frame ${r.frame_ms.toFixed(1)} ms (${sso}), ${r.size}, view ${r.mode}`);
      for (let i = 0; i < passes.length; i += 4) {
        lines.push("  " + passes.slice(i, i + 4).join("  "));
      }
    }
    if (r.camera) lines.push(r.camera);
    if (r.note) lines.push(r.note);
    readout.textContent = lines.join("\n");
  }
  model.on("change:frame", showFrame);
  model.on("change:readout", showReadout);
  showFrame();
  showReadout();
  return () => url && URL.revokeObjectURL(url);
}

function settingsPanel(model, root, modes, panel) {
  // The view modes' menu and a control per setting; values and greyed-out keys from the kernel.
  function buildModes() {
    const options = model.get("modes").map((m) => el("option", { value: m.key, text: m.label }));
    modes.replaceChildren(...options);
    modes.value = model.get("mode");
  }
  modes.addEventListener("change", () => model.send({ kind: "mode", key: modes.value }));
  model.on("change:mode", () => (modes.value = model.get("mode")));
  model.on("change:modes", buildModes);

  const setters = {};
  function showValues() {
    const values = model.get("values");
    const disabled = model.get("disabled") || [];
    root.dataset.settingsVersion = String(model.get("settings_version"));
    for (const [key, w] of Object.entries(setters)) {
      if (key in values) {
        w.set(values[key]);
        w.row.dataset.value = JSON.stringify(values[key]); // what the kernel took
      }
      w.row.classList.toggle("sso-unused", disabled.includes(key));
    }
  }
  function buildPanel() {
    panel.replaceChildren();
    const groups = {};
    for (const c of model.get("controls")) {
      if (!groups[c.group]) {
        const box = el("details", { class: "sso-group" }, el("summary", { text: c.group }));
        box.open = Object.keys(groups).length < 2;
        groups[c.group] = box;
        panel.append(box);
      }
      const w = control(c, (key, value) => {
        w.row.dataset.sent = JSON.stringify(value); // what the kernel is asked
        model.send({ kind: "set", key, value });
      });
      setters[c.key] = w;
      groups[c.group].append(w.row);
    }
    showValues();
  }
  model.on("change:controls", buildPanel);
  model.on("change:values", showValues);
  model.on("change:disabled", showValues);
  buildModes();
  buildPanel();
}

function cameraInput(model, img) {
  // Drags in the image as the window's buttons: left orbits, shift + left or middle pans, the
  // wheel zooms. Moves are summed and sent once per animation frame, in image pixels.
  let drag = null;
  let pending = { orbit: [0, 0], pan: [0, 0], zoom: 0 };
  let scheduled = false;
  function flush() {
    scheduled = false;
    for (const how of ["orbit", "pan"]) {
      const [dx, dy] = pending[how];
      if (dx || dy) model.send({ kind: how, dx, dy });
    }
    if (pending.zoom) model.send({ kind: "zoom", steps: pending.zoom });
    pending = { orbit: [0, 0], pan: [0, 0], zoom: 0 };
  }
  function schedule() {
    if (!scheduled) {
      scheduled = true;
      requestAnimationFrame(flush);
    }
  }
  const scale = () => (img.clientWidth ? img.naturalWidth / img.clientWidth : 1);
  img.addEventListener("pointerdown", (e) => {
    const pan = e.button === 1 || (e.button === 0 && e.shiftKey);
    const how = pan ? "pan" : e.button === 0 ? "orbit" : null;
    if (!how) return;
    drag = { how, x: e.clientX, y: e.clientY };
    img.setPointerCapture(e.pointerId);
    e.preventDefault();
  });
  img.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const s = scale();
    pending[drag.how][0] += (e.clientX - drag.x) * s;
    pending[drag.how][1] += (e.clientY - drag.y) * s;
    drag.x = e.clientX;
    drag.y = e.clientY;
    schedule();
  });
  const end = () => (drag = null);
  img.addEventListener("pointerup", end);
  img.addEventListener("pointercancel", end);
  const wheel = (e) => {
    e.preventDefault();
    pending.zoom += -e.deltaY / 100; // one notch of a mouse wheel: one zoom step
    schedule();
  };
  img.addEventListener("wheel", wheel, { passive: false });
  img.addEventListener("contextmenu", (e) => e.preventDefault());
}

function render({ model, el: root }) {
  root.classList.add("sso-viewer");
  const img = el("img", { class: "sso-image", draggable: "false", alt: "obscurances frame" });
  const readout = el("pre", { class: "sso-readout" });
  const error = el("div", { class: "sso-error" });
  const modes = el("select", { class: "sso-modes", title: "what the image shows" });
  const panel = el("div", { class: "sso-panel" });
  const all = el("button", { text: "frame all", title: "frame the whole scene (F in the window)" });
  all.addEventListener("click", () => model.send({ kind: "frame_all" }));
  const presets = el("select", { class: "sso-presets", title: "named settings, as --preset" });
  presets.append(el("option", { value: "", text: "preset..." }));
  for (const name of model.get("presets")) {
    presets.append(el("option", { value: name, text: name }));
  }
  presets.addEventListener("change", () => {
    if (presets.value) model.send({ kind: "preset", name: presets.value });
    presets.value = "";
  });
  root.append(
    el("div", { class: "sso-left" }, img, readout, error),
    el("div", { class: "sso-right" }, el("div", { class: "sso-top" }, modes, presets, all), panel),
  );
  const showError = () => (error.textContent = model.get("error"));
  model.on("change:error", showError);
  showError();
  settingsPanel(model, root, modes, panel);
  cameraInput(model, img);
  return frames(model, root, img, readout);
}

export default { render };
