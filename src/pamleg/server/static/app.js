// pamleg explore: draws what pamleg's JSON API answers; computes no physics.
"use strict";
(() => {
  const $ = (id) => document.getElementById(id);
  const SVGNS = "http://www.w3.org/2000/svg";
  const COLOURS = ["#2563eb", "#d97706", "#7c3aed", "#059669", "#db2777", "#0891b2"];
  const STALE_MS = 250;  // ms: an answer older than the controls is drawn only this late
  const st = { info: null, view: null, motion: null, legs: [], busy: false, again: false,
    gen: 0, since: null, cache: new Map(), drawn: {}, lastDraw: 0 };

  // ------------------------------------------------------------------ helpers
  const fmt = (x, digits = 4) => (x === null || x === undefined || !isFinite(x)) ? "–"
    : Math.abs(x) >= 1e5 || (Math.abs(x) < 1e-3 && x !== 0) ? x.toExponential(digits - 1)
    : Number(x.toPrecision(digits)).toString();
  const deg = (rad) => rad * 180 / Math.PI;  // unit conversion for display only
  function el(tag, attrs = {}, parent = null, text = null) {
    const e = document.createElementNS(tag === "div" || tag === "span" ? "http://www.w3.org/1999/xhtml" : SVGNS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    if (text !== null) e.textContent = text;
    if (parent) parent.appendChild(e);
    return e;
  }
  function num(value, unit, digits) {  // a shown number: its full value in data-value
    return `<span class="num" data-value="${value}">${fmt(value, digits)}</span>` +
      (unit ? ` <span class="unit">${unit}</span>` : "");
  }
  function mat(m, unit) {
    const big = Math.max(...m.flat().map(Math.abs));
    const cell = (x) => Math.abs(x) <= 1e-12 * big ? `<span class="num" data-value="${x}">0</span>` : num(x, "", 4);
    return `<span class="mat">${m.flat().map(cell).join("")}</span>` +
      ` <span class="unit">${unit}</span>`;
  }
  class ApiError extends Error {}
  async function api(endpoint, params) {
    const q = new URLSearchParams();
    for (const [k, v] of params) q.append(k, v);
    const legName = $("leg").value;
    if (legName) q.append("leg", legName);
    const r = await fetch(`/api/${endpoint}?${q}`);
    const body = await r.json();
    if (!r.ok) throw new ApiError(body.error || `HTTP ${r.status}`);
    return body;
  }
  function showMessage(text) {
    const m = $("message");
    m.hidden = !text;
    m.textContent = text || "";
  }
  const ellipseParams = () => [["a", $("a").value.trim()], ["b", $("b").value.trim()],
    ["theta_e_deg", $("theta").value.trim()]];
  const mode = () => document.querySelector("input[name=mode]:checked").value;

  // ------------------------------------------------------------------ controls
  function link(rangeId, textId) {
    const r = $(rangeId), t = $(textId);
    r.addEventListener("input", () => { t.value = r.value; t.classList.remove("invalid"); changed(textId); });
    t.addEventListener("change", () => { if (t.value.trim() !== "" && isFinite(Number(t.value))) r.value = t.value; changed(textId); });
    if (t.value !== "") r.value = t.value;
  }
  function setupPressures() {
    const box = $("pressure-ctls");
    box.innerHTML = "";
    for (const name of st.info.muscle_names) {
      const pmax = st.info.muscles[name].p_max / 1e6;
      const d = el("div", { class: "ctl" }, box);
      d.innerHTML = `<label for="p-${name}">${name} <span class="unit">MPa</span></label>` +
        `<input type="range" id="p-${name}-range" min="0" max="${pmax}" step="${pmax / 100}" aria-label="${name} pressure slider">` +
        `<input type="text" id="p-${name}" inputmode="decimal" value="${(pmax / 2).toString()}">`;
      link(`p-${name}-range`, `p-${name}`);
    }
  }
  function setupPosture() {
    const lim = st.info.limits;
    for (const [j, id] of [["knee", "knee"], ["hip", "hip"]]) {
      const r = $(`${id}-range`);
      r.min = deg(lim[j][0]).toFixed(1); r.max = deg(lim[j][1]).toFixed(1);
      if ($(id).value === "" || !isFinite(Number($(id).value))) $(id).value = ((Number(r.min) + Number(r.max)) / 2).toFixed(1);
      r.value = $(id).value;
    }
  }
  function changed(what) {
    if (["a", "b", "theta"].includes(what)) return schedule(true);
    return schedule(false);
  }
  function schedule(withPlan) {  // coalesce: at most one update in flight, then the latest
    st.needPlan = st.needPlan || withPlan;
    if (st.since === null) st.since = performance.now();  // the oldest change not yet drawn
    if (st.busy) { st.again = true; return; }
    run();
  }
  async function run() {
    st.busy = true;
    document.body.dataset.busy = "1";
    const since = st.since === null ? performance.now() : st.since;
    st.since = null;
    const needPlan = st.needPlan || (!st.view && mode() === "takeoff"); st.needPlan = false;
    const gen = ++st.gen;  // a leg chosen meanwhile makes this update stale: not drawn
    try {
      const d = await gather(needPlan);
      if (gen !== st.gen) return;
      const drawn = performance.now();
      // a newer change waits: this answer is stale, not drawn (unless nothing was drawn for
      // STALE_MS, so that a long drag still shows where it goes)
      if (st.again && drawn - st.lastDraw < STALE_MS) {
        document.body.dataset.stale = String(Number(document.body.dataset.stale || 0) + 1);
        st.since = Math.min(st.since === null ? since : st.since, since);
        st.needPlan = st.needPlan || needPlan;
        return;
      }
      if (needPlan) st.view = d.view;
      if (d.motion) st.motion = d.motion;
      draw(d);
      showMessage(d.planError);
      const end = st.lastDraw = performance.now();  // from the change to every view redrawn
      Object.assign(document.body.dataset, { updateMs: (end - since).toFixed(1),
        fetchMs: (drawn - since).toFixed(1), drawMs: (end - drawn).toFixed(1) });
    } catch (e) {
      if (!(e instanceof ApiError)) throw e;
      if (gen !== st.gen) return;
      if (st.again) { st.needPlan = st.needPlan || needPlan; return; }  // stale: the next tells
      if (needPlan && e.plan) st.view = null;
      showMessage(e.message);
      if (!st.view) $("plan-svg").innerHTML = "";
    } finally {
      st.busy = false;
      document.body.dataset.busy = st.again ? "1" : "0";
      document.body.dataset.state = "ready";
      document.body.dataset.updates = String(Number(document.body.dataset.updates) + 1);
      if (st.again) { st.again = false; run(); }
    }
  }

  // ------------------------------------------------------------------ data
  async function refreshLeg() {
    st.gen++;  // an update in flight is for the previous leg
    st.info = await api("leg-info", []);
    $("leg-source").textContent = st.info.source;
    setupPressures();
    setupPosture();
    st.view = null;
    st.motion = null;  // the take-off's samples: the same for every ellipse of a leg
    st.drawn = {};
  }
  async function cached(endpoint, params) {  // posture-only answers: the same for every ellipse
    const key = `${endpoint}?${new URLSearchParams(params)}&leg=${$("leg").value}`;
    if (!st.cache.has(key)) {
      const p = api(endpoint, params);
      p.catch(() => st.cache.delete(key));
      st.cache.set(key, p);
      if (st.cache.size > 200) st.cache.delete(st.cache.keys().next().value);
    }
    return st.cache.get(key);
  }
  async function fetchView(ellipse, extra) {  // /api/plan-view: the plan's curves, `at` a sample
    for (const id of ["a", "b", "theta"]) $(id).classList.remove("invalid");
    let view;
    try {
      view = await api("plan-view", [...ellipse, ...extra]);
    } catch (e) {
      const m = /argument --(a|b|theta-e-deg)\b/.exec(e.message);
      if (m) $({ a: "a", b: "b", "theta-e-deg": "theta" }[m[1]]).classList.add("invalid");
      e.plan = true;
      throw e;
    }
    const n = view.samples, tr = $("time");
    tr.max = String(n - 1);
    if (Number(tr.value) > n - 1) tr.value = String(n - 1);
    const a = Number(ellipse[0][1]), b = Number(ellipse[1][1]);
    const sc = Math.sqrt(a * b);
    if (document.activeElement !== $("scale-in")) $("scale-in").value = String(Number(sc.toPrecision(4)));
    if (document.activeElement !== $("scale-range")) $("scale-range").value = String(sc);
    return view;
  }
  function sample() { return Number($("time").value); }
  function plannedPressures(view, i) {  // MPa, by muscle name
    const out = {};
    for (const name of st.info.muscle_names) {
      const p = view.pressures[name][i];
      out[name] = p === null ? null : p / 1e6;
    }
    return out;
  }
  async function gather(needPlan) {  // every answer the views draw; nothing drawn yet
    const takeoff = mode() === "takeoff", setP = $("forward").checked || !takeoff;
    const ellipse = ellipseParams();  // this update's request: what it draws, whatever moves later
    let motion = st.motion, view = needPlan ? null : st.view, planError = null;
    // the take-off's samples known: the plan and the numbers at the sample in one round trip
    const atSample = needPlan && takeoff && !setP && motion !== null;
    let viewP = Promise.resolve();
    if (needPlan) {
      viewP = fetchView(ellipse, atSample ? [["sample", String(sample())]] : []).then((v) => { view = v; },
        (e) => {
          if (!(e instanceof ApiError) || takeoff) throw e;
          planError = e.message;  // a free posture needs no plan
        });
    }
    if (takeoff && !motion) {
      await viewP;
      motion = { t: view.t, knee: view.posture.knee, hip: view.posture.hip };
    }
    const i = sample();
    let knee, hip;
    if (takeoff) {  // the take-off's posture does not depend on the ellipse: no need to wait
      knee = deg(motion.knee[i]); hip = deg(motion.hip[i]);
    } else {
      knee = $("knee").value.trim(); hip = $("hip").value.trim();
    }
    const posture = [["knee_deg", String(knee)], ["hip_deg", String(hip)]];
    if (takeoff) posture.push(["ignore_limits", "1"]);
    const [a, b, th] = ellipse.map(([, v]) => Number(v));
    const e2jP = atSample ? null : api("ellipse-to-joint", [...ellipse, ...posture]);
    const early = Promise.allSettled([  // awaited below, after the plan
      e2jP || Promise.resolve(null),
      cached("geometry", posture),
      cached("realisable", [...posture, ["scale", String(Math.sqrt(a * b))]]),
    ]);
    await viewP;
    const forward = setP || !view;
    const pressures = forward ? Object.fromEntries(st.info.muscle_names.map((n) => [n, $(`p-${n}`).value.trim()]))
      : plannedPressures(view, i);
    let stiff, foot = null;
    if (atSample) {
      stiff = view.at.stiffness;
    } else {
      const pArgs = Object.entries(pressures).filter(([, v]) => v !== null).map(([n, v]) => ["pressure", `${n}=${v}`]);
      [stiff, foot] = await Promise.all([
        api("stiffness", [...posture, ...pArgs]),
        forward ? api("foot-ellipse", [...posture, ...pArgs]) : Promise.resolve(null),
      ]);
    }
    const settled = await early;  // the first refusal in this order is the one shown
    const refused = settled.find((r) => r.status === "rejected");
    if (refused) throw refused.reason;
    const [e2jAnswer, geo, real] = settled.map((r) => r.value);
    const e2j = atSample ? view.at.ellipse_to_joint : e2jAnswer;
    // the realised ellipse: the plan's at this sample, or that of the pressures set
    const realised = !forward ? { a: view.realised.a[i], b: view.realised.b[i],
      theta_e: view.realised.theta_e[i] } : foot;
    return { takeoff, forward, i, knee, hip, a, b, th, e2j, stiff, geo, real, realised, pressures,
      view, motion, planError };
  }
  function draw(d) {
    if (d.takeoff) {
      $("time-out").textContent = `${fmt(d.motion.t[d.i])}`;
      $("time-out").dataset.value = String(d.motion.t[d.i]);
    }
    drawLeg(d.geo, d.stiff, d.realised, d.a, d.b, d.th);
    showNumbers(d);
    drawBars(d.pressures, d.stiff);
    drawRealisable(d.real, d.a, d.b, d.th);
    if (st.view) drawPlan(d.takeoff ? d.i : null);
  }

  // ------------------------------------------------------------------ views
  function drawLeg(geo, stiff, realised, a, b, th) {  // the ellipse requested: a, b (m), th (deg)
    const svg = $("leg-svg"); svg.innerHTML = "";
    // fit every drawn point (joints, muscle ends, the ellipses' boxes) into the 400 x 400 box
    const xs = [], ys = [];
    const add = (p, r = 0) => { xs.push(p[0] - r, p[0] + r); ys.push(p[1] - r, p[1] + r); };
    Object.values(geo.points).forEach((p) => add(p));
    Object.values(geo.muscles).forEach((m) => { add(m.origin); add(m.insertion); });
    add(geo.points.foot, Math.max(a, b));
    const hasReal = realised && realised.a !== null && realised.b !== null;
    if (hasReal) add(geo.points.foot, Math.max(realised.a, realised.b));
    add([0, 0.12]);
    const [xl, xh, yl, yh] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    const s = Math.min(360 / (xh - xl), 350 / (yh - yl));  // px per m
    const cx = (xl + xh) / 2, cy = (yl + yh) / 2;
    const g = el("g", { transform: `translate(${200 - cx * s} ${195 + cy * s}) scale(${s} ${-s})` }, svg);
    const toPx = (x, y) => [200 + (x - cx) * s, 195 - (y - cy) * s];
    const R = Math.max(xh - xl, yh - yl);
    const P = geo.points, lw = 2 / s;
    el("line", { x1: -R, y1: 0, x2: R, y2: 0, stroke: "#d0d5dd", "stroke-width": 1 / s }, g);
    el("rect", { x: -0.05, y: 0, width: 0.1, height: 0.12, fill: "#eef0f3", stroke: "#98a2b3", "stroke-width": 1 / s }, g);
    const fmax = Math.max(1, ...Object.values(stiff.muscles).map((m) => Math.abs(m.force)));
    st.info.muscle_names.forEach((name, k) => {
      const m = geo.muscles[name], f = stiff.muscles[name];
      const w = (1.5 + 5 * Math.abs(f.force) / fmax) / s;
      const light = Math.round(80 - 55 * Math.abs(f.force) / fmax);
      const line = el("line", { x1: m.origin[0], y1: m.origin[1], x2: m.insertion[0], y2: m.insertion[1],
        stroke: f.state === "ok" ? `hsl(215 80% ${light}%)` : "#b42318", "stroke-width": w,
        "stroke-linecap": "round", class: "muscle", "data-muscle": name }, g);
      if (f.state !== "ok") line.setAttribute("stroke-dasharray", `${4 / s} ${3 / s}`);
      const mx = (m.origin[0] + m.insertion[0]) / 2, my = (m.origin[1] + m.insertion[1]) / 2;
      const [px, py] = toPx(mx, my);
      const t = el("text", { x: px + 8, y: py, "font-size": 12, class: "mlabel" }, svg, `${name} ${fmt(f.force, 3)} N`);
      t.style.fill = COLOURS[k % COLOURS.length];  // CSSOM: the page's CSP refuses style attributes
    });
    const pts = ["hip", "knee", "ankle", "foot"].map((n) => P[n]);
    el("polyline", { points: pts.map((p) => p.join(",")).join(" "), fill: "none", stroke: "#1d2430",
      "stroke-width": 3 * lw, "stroke-linejoin": "round" }, g);
    for (const p of pts) el("circle", { cx: p[0], cy: p[1], r: 4 / s, fill: "#fff", stroke: "#1d2430", "stroke-width": lw }, g);
    const foot = P.foot;
    const ell = (A, B, thDeg, cls, dash) => el("ellipse", { cx: 0, cy: 0, rx: A, ry: B, fill: "none",
      stroke: cls === "req" ? "#2563eb" : "#d97706", "stroke-width": 2 / s, "stroke-dasharray": dash,
      transform: `translate(${foot[0]} ${foot[1]}) rotate(${-thDeg})`, class: cls }, g);
    ell(a, b, th, "req", "none");
    if (hasReal) ell(realised.a, realised.b, deg(realised.theta_e), "real", `${5 / s} ${3 / s}`);
    const bar = 0.1 * s;  // a 10 cm scale bar
    el("line", { x1: 12, x2: 12 + bar, y1: 390, y2: 390, stroke: "#1d2430", "stroke-width": 2 }, svg);
    el("text", { x: 16 + bar, y: 394 }, svg, "10 cm");
  }
  function showNumbers(o) {
    const { e2j, stiff } = o;
    const rows = [];
    rows.push(["posture", `knee ${num(Number(o.knee), "deg")}, hip ${num(Number(o.hip), "deg")}` +
      (o.takeoff ? `, t ${num(st.motion.t[o.i], "s")}` : "")]);
    rows.push(["K<sub>q</sub> target (J<sup>T</sup>K<sub>F</sub>J)", `<span id="kq-target">${mat(e2j.K_q, "N m/rad")}</span>`]);
    rows.push(["k<sub>knee</sub>, k<sub>hip</sub>, coupling", `<span id="k-target">${num(e2j.k_knee, "")}, ${num(e2j.k_hip, "")}, ${num(e2j.coupling, "N m/rad")}</span>`]);
    rows.push(["K<sub>F</sub> requested", mat(e2j.K_F, "N/m")]);
    const r = o.realised;
    const ellipseText = r.a === null || r.b === null ? `<span class="muted">none: K<sub>F</sub> is not positive definite</span>`
      : `a ${num(r.a, "m")}, b ${num(r.b, "m")}, θe ${num(deg(r.theta_e), "deg")}`;
    if (!o.forward) {
      const K = st.view.K_q_realised;  // K11, K12, K21, K22 over the samples
      rows.push(["K<sub>q</sub> realised (plan)", `<span id="kq-real">${mat([[K[0][o.i], K[1][o.i]], [K[2][o.i], K[3][o.i]]], "N m/rad")}</span>`]);
      rows.push(["realised ellipse", `<span id="ellipse-real">${ellipseText}</span>`]);
      rows.push(["foot stiffness error", num(st.view.error[o.i], "(relative)")]);
    } else {
      rows.push(["K<sub>q</sub> realised (pressures)", `<span id="kq-real">${mat(stiff.K_q, "N m/rad")}</span>`]);
      rows.push(["K<sub>F</sub> realised (Eq. 16)", mat(o.realised.K_F, "N/m")]);
      rows.push(["realised ellipse", `<span id="ellipse-real">${ellipseText}</span>`]);
    }
    rows.push(["torque of the muscles", `knee ${num(stiff.torque[0], "")}, hip ${num(stiff.torque[1], "N m")}`]);
    $("numbers").tBodies[0].innerHTML = rows.map(([k, v]) => `<tr><td>${k}</td><td>${v}</td></tr>`).join("");
    const badge = $("feasibility");
    if (!o.forward) {
      const ok = st.view.feasible[o.i];
      badge.className = "badge " + (ok ? "ok" : "bad");
      badge.textContent = ok ? "feasible" : `infeasible: ${st.view.reason[o.i]}`;
    } else {
      const bad = Object.entries(stiff.muscles).filter(([, m]) => m.state !== "ok");
      badge.className = "badge " + (bad.length ? "bad" : "ok");
      badge.textContent = bad.length ? `muscle state: ${bad.map(([n, m]) => `${n} ${m.state}`).join(", ")}` : "all muscles ok";
    }
  }
  function drawBars(pressures, stiff) {
    const box = $("bars"); box.innerHTML = "";
    st.info.muscle_names.forEach((name, k) => {
      const pmax = st.info.muscles[name].p_max / 1e6, p = stiff.muscles[name].pressure / 1e6;
      const frac = Math.max(0, Math.min(1, p / pmax));
      const over = p > pmax * (1 + 1e-9) || p < 0;
      const d = el("div", { class: "bar", "data-muscle": name }, box);
      d.innerHTML = `<span>${name}</span><span class="track"><span class="fill${over ? " over" : ""}"></span></span>` +
        `<span class="val">${num(p, "")} / ${fmt(pmax, 3)} <span class="unit">MPa</span></span>`;
      const fill = d.querySelector(".fill");  // CSSOM: the page's CSP refuses style attributes
      fill.style.width = `${(100 * frac).toFixed(1)}%`;
      fill.style.background = COLOURS[k % COLOURS.length];
    });
    $("muscles").tBodies[0].innerHTML = st.info.muscle_names.map((n) => {
      const m = stiff.muscles[n];
      return `<tr data-muscle="${n}"><td>${n}</td><td class="num">${num(m.pressure / 1e6, "")}</td><td class="num">${num(m.force, "")}</td><td>${m.state}</td></tr>`;
    }).join("");
  }
  function drawRealisable(real, a, b, thetaDeg) {  // the grid only when its answer changed; the circle always
    const svg = $("real-svg");
    const G = real.grid, nt = G.theta_e.length, nr = G.ratio.length;
    const x0 = 44, y0 = 10, W = 340, H = 180, cw = W / nt, ch = H / nr;
    if (st.drawn.real !== real) {
      svg.innerHTML = "";
      el("rect", { x: x0, y: y0, width: W, height: H, fill: "#eef0f3" }, svg);
      for (let i = 0; i < nt; i++) {  // one rectangle per run of realisable cells in a column
        for (let j = 0; j < nr; j++) {
          if (!G.realisable[i][j]) continue;
          let k = j;
          while (k + 1 < nr && G.realisable[i][k + 1]) k++;
          el("rect", { x: x0 + i * cw, y: y0 + H - (k + 1) * ch, width: cw + 0.3, height: (k - j + 1) * ch,
            fill: "#86efac", class: "cell" }, svg);
          j = k;
        }
      }
      el("rect", { x: x0, y: y0, width: W, height: H, fill: "none", stroke: "#98a2b3" }, svg);
      const rmax = G.ratio[nr - 1];
      for (const t of [0, 45, 90, 135, 180]) el("text", { x: x0 + W * t / 180 - 8, y: y0 + H + 14 }, svg, `${t}`);
      for (const r of [1, (1 + rmax) / 2, rmax]) el("text", { x: x0 - 30, y: y0 + H - H * (r - 1) / (rmax - 1) + 4 }, svg, fmt(r, 3));
      el("text", { x: x0 + W / 2 - 30, y: y0 + H + 30 }, svg, "θe (deg)");
      el("text", { x: 2, y: y0 + H / 2 + 24 }, svg, "a/b");
      st.drawn.real = real;
    }
    const old = $("real-marker");
    if (old) old.remove();
    const rmax = G.ratio[nr - 1];
    const th = ((thetaDeg % 180) + 180) % 180, ratio = a / b;
    if (ratio >= 1 && ratio <= rmax) {
      el("circle", { cx: x0 + W * th / 180, cy: y0 + H - H * (ratio - 1) / (rmax - 1), r: 5, fill: "none",
        stroke: "#2563eb", "stroke-width": 2.5, id: "real-marker" }, svg);
    }
    const used = Object.entries(real.muscles).filter(([, m]) => m.used).map(([n]) => n);
    $("real-text").innerHTML = `Green: foot ellipses with √(ab) = ${num(G.scale, "m")} that the muscles ` +
      `realise exactly over 0..p<sub>max</sub> (${num(100 * real.fraction_realisable, "%", 3)} of the grid; ` +
      `K<sub>q</sub> set: a ${real.dimension}-D zonotope, ${real.vertices.length} vertices; muscles in it: ${used.join(", ") || "none"}). ` +
      (ratio >= 1 && ratio <= rmax ? "Circle: the requested ellipse." : "The requested a/b is outside the grid (1..5).");
  }
  function drawPlan(cursor) {  // the curves only when the plan (or the width) changed; the cursor always
    const svg = $("plan-svg");
    const P = st.view, t = P.t, n = t.length;
    const VW = Math.max(320, Math.round(st.planWidth || 800));  // read by a ResizeObserver:
    // svg.clientWidth here would lay the page out again in the middle of the redraw
    const x0 = 56, y0 = 10, W = VW - 80, H = 190;
    const X = (x) => x0 + W * (x - t[0]) / (t[n - 1] - t[0] || 1);
    if (st.drawn.plan !== P || st.drawn.planWidth !== VW || !svg.firstChild) {
      svg.innerHTML = "";
      svg.setAttribute("viewBox", `0 0 ${VW} 240`);
      const pm = Math.max(...st.info.muscle_names.map((m) => st.info.muscles[m].p_max)) / 1e6;
      let ymax = pm * 1.1, ymin = 0;
      for (const m of st.info.muscle_names) for (const p of P.pressures[m]) if (p !== null) {
        ymax = Math.max(ymax, p / 1e6); ymin = Math.min(ymin, p / 1e6);
      }
      const Y = (y) => y0 + H - H * (y - ymin) / (ymax - ymin);
      for (let i = 0; i < n; i++) if (!P.feasible[i]) {
        const w = W / Math.max(1, n - 1);
        el("rect", { x: X(t[i]) - w / 2, y: y0, width: w, height: H, fill: "#fee4e2", class: "infeasible" }, svg);
      }
      el("rect", { x: x0, y: y0, width: W, height: H, fill: "none", stroke: "#98a2b3" }, svg);
      for (let k = 0; k <= 4; k++) {
        const v = ymin + (ymax - ymin) * k / 4;
        el("line", { x1: x0, x2: x0 + W, y1: Y(v), y2: Y(v), stroke: "#eef0f3" }, svg);
        el("text", { x: 4, y: Y(v) + 4 }, svg, fmt(v, 3));
        const tv = t[0] + (t[n - 1] - t[0]) * k / 4;
        el("text", { x: X(tv) - 10, y: y0 + H + 14 }, svg, fmt(tv, 3));
      }
      el("line", { x1: x0, x2: x0 + W, y1: Y(pm), y2: Y(pm), stroke: "#b42318", "stroke-dasharray": "6 4" }, svg);
      el("text", { x: x0 + W - 60, y: Y(pm) - 4 }, svg, "p_max");
      el("text", { x: x0 + W / 2 - 10, y: y0 + H + 30 }, svg, "t (s)");
      el("text", { x: 4, y: y0 + H / 2 + 22 }, svg, "MPa");
      st.info.muscle_names.forEach((m, k) => {
        const pts = [];
        P.pressures[m].forEach((p, i) => { if (p !== null) pts.push(`${X(t[i]).toFixed(1)},${Y(p / 1e6).toFixed(1)}`); });
        el("polyline", { points: pts.join(" "), fill: "none", stroke: COLOURS[k % COLOURS.length], "stroke-width": 2,
          class: "pressure", "data-muscle": m }, svg);
        el("text", { x: x0 + 8 + 70 * k, y: y0 + 14 }, svg, `— ${m}`).style.fill = COLOURS[k % COLOURS.length];
      });
      const bad = P.feasible.filter((f) => !f).length;
      $("plan-text").innerHTML = `${n} samples over ${num(t[n - 1] - t[0], "s")}; ${bad ? `${bad} infeasible (red): ${P.runs.join("; ")}` : "all feasible"}.`;
      st.drawn.plan = P; st.drawn.planWidth = VW;
    }
    const old = $("cursor");
    if (old) old.remove();
    if (cursor !== null) el("line", { x1: X(t[cursor]), x2: X(t[cursor]), y1: y0, y2: y0 + H, stroke: "#1d2430", "stroke-width": 1.5, id: "cursor" }, svg);
  }

  // ------------------------------------------------------------------ start
  async function start() {
    const legs = await api("legs", []);
    const sel = $("leg");
    for (const n of legs.legs) {  // a start-up leg's label is a file name: text, not HTML
      const o = document.createElement("option");
      o.value = n; o.textContent = n; sel.appendChild(o);
    }
    sel.value = legs.default;
    await refreshLeg();
    if (st.info.study) {
      $("a").value = String(st.info.study.a); $("b").value = String(st.info.study.b);
      $("theta").value = String(deg(st.info.study.theta_e));
    }
    link("a-range", "a"); link("b-range", "b"); link("theta-range", "theta");
    const scaleBox = $("scale-in"), scaleRange = $("scale-range");
    const rescale = (v) => {  // a, b = s sqrt(a/b), s / sqrt(a/b): the same shape, scaled
      const a = Number($("a").value), b = Number($("b").value), sNew = Number(v);
      if (!(a > 0 && b > 0 && sNew > 0)) { $("a").value = v; return changed("a"); }
      const r = Math.sqrt(a / b);
      $("a").value = String(Number((sNew * r).toPrecision(6)));
      $("b").value = String(Number((sNew / r).toPrecision(6)));
      $("a-range").value = $("a").value; $("b-range").value = $("b").value;
      changed("a");
    };
    scaleRange.addEventListener("input", () => { scaleBox.value = scaleRange.value; rescale(scaleRange.value); });
    scaleBox.addEventListener("change", () => rescale(scaleBox.value.trim()));
    link("knee-range", "knee"); link("hip-range", "hip");
    $("time").addEventListener("input", () => schedule(false));
    $("forward").addEventListener("change", () => schedule(false));
    for (const r of document.querySelectorAll("input[name=mode]")) r.addEventListener("change", () => {
      document.body.className = `mode-${mode()}`; schedule(false);
    });
    sel.addEventListener("change", async () => {
      try { await refreshLeg(); } catch (e) { showMessage(e.message); return; }
      schedule(true);
    });
    document.body.className = `mode-${mode()}`;
    const planSvg = $("plan-svg");
    st.planWidth = planSvg.clientWidth;
    new ResizeObserver(() => {  // the chart's width: its curves redrawn to fit
      const w = planSvg.clientWidth;
      if (w === st.planWidth) return;
      st.planWidth = w;
      if (st.view && !st.busy) drawPlan(mode() === "takeoff" ? sample() : null);
    }).observe(planSvg);
    schedule(true);
  }
  start().catch((e) => showMessage(String(e.message || e)));
})();
