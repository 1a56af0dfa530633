/* homenav episode viewer: replays the runs embedded in this page (written for homenav, MIT).
 *
 * Data: the JSON in #homenav-data (homenav.plotting.viewer writes it). Numeric arrays are
 * {d: dtype, s: shape, z: base64 of zlib bytes}, inflated here with the browser's
 * DecompressionStream. Conventions as in homenav: world (x, y) metres with y up; map cell
 * (row, col) with row 0 at the top, cell (r, c) spanning x in [ox + c res, ox + (c+1) res) and
 * y in [oy + (rows-1-r) res, oy + (rows-r) res) -- the pointer readout mirrors GridMap.world_to_cell.
 *
 * window.homenavViewer exposes the state for tests and scripting: ready, error, setStep(k),
 * step, kMax, setLayer(name, on), setRun(i, on), worldToCanvas(x, y), canvasToWorld(px, py),
 * runIndex(r, k), drawn (what the last frame drew), loadMs (inflate + build), readyAtMs (since
 * the navigation started).
 */
(function () {
  "use strict";
  const api = (window.homenavViewer = { ready: false, error: null });
  const $ = (id) => document.getElementById(id);
  const COLORS = { free: "#ffffff", occupied: "#3a3a3a", inflated: "#f3d2b3", path: "#d62828",
    points: "#1d3557", start: "#2a9d8f", goal: "#e9c46a", obstacle: "#5a5a5a", unmapped: "#b5651d",
    scan: "#d6336c", track: "#7048e8", mark: "#f08c00" };
  const LAYERS = [
    ["map", "map", true], ["inflated", "inflated map", true], ["path", "global path", true],
    ["points", "jump points", true], ["waypoints", "waypoints", true], ["waypoint", "tracked waypoint", true],
    ["trail", "robot trail", true], ["obstacles", "moving obstacles", true], ["samples", "DWA samples", true],
    ["robot", "robot", true], ["ends", "start and goal", true],
    ["world", "not on the map", true], ["scan", "LiDAR scan", true], ["tracks", "tracked movers", true],
    ["marks", "local map", true], ["estimate", "pose estimate", true],
  ];
  // the perception layers appear only for a run that sensed through a LiDAR
  const PERCEPTION_LAYERS = ["scan", "tracks", "marks", "estimate"];

  function note(text, cls) {
    const p = document.createElement("p");
    p.className = "note" + (cls ? " " + cls : "");
    p.textContent = text;
    $("notes").appendChild(p);
  }

  function fail(err) {
    api.error = String(err && err.message ? err.message : err);
    note("The viewer could not start: " + api.error, "error");
  }

  async function inflate(a) {
    if (a == null) return null;
    const raw = atob(a.z);
    const bytes = new Uint8Array(raw.length);
    for (let i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream("deflate"));
    const buf = await new Response(stream).arrayBuffer();
    const T = { f4: Float32Array, i4: Int32Array, i2: Int16Array, i1: Int8Array, u1: Uint8Array }[a.d];
    if (!T) throw new Error("unknown array type " + a.d);
    const data = new T(buf);
    data.shape = a.s;
    return data;
  }

  async function decodeRun(r) {
    const keys = ["xy", "theta", "v", "omega", "alpha", "beta", "gamma", "waypoint_index", "waypoints",
      "path", "points", "obstacles"];
    const vals = await Promise.all(keys.map((k) => inflate(r[k])));
    const run = Object.assign({}, r);
    keys.forEach((k, i) => (run[k] = vals[i]));
    run.nObstacles = r.obstacle_radii_m.length;
    run.world = await inflate(r.world_cells);
    if (r.perception) {
      const P = r.perception;
      const ragged = async (g) => {
        const [counts, rows] = await Promise.all([inflate(g.counts), inflate(g.rows)]);
        const offsets = new Int32Array(counts.length + 1);
        for (let i = 0; i < counts.length; i++) offsets[i + 1] = offsets[i] + counts[i];
        return { rows, offsets };
      };
      const [est, steps, points, tracks, marks] = await Promise.all(
        [inflate(P.est), inflate(P.scan_steps), ragged(P.points), ragged(P.tracks), ragged(P.marks)]);
      run.perception = { est, steps, points, tracks, marks, cell: P.cell_m, unit: P.points_unit_m };
    }
    if (r.samples) {
      const s = r.samples;
      const [counts, chosen, delta, adm] = await Promise.all(
        [inflate(s.counts), inflate(s.chosen), inflate(s.delta), inflate(s.admissible)]);
      const offsets = new Int32Array(counts.length + 1);
      for (let i = 0; i < counts.length; i++) offsets[i + 1] = offsets[i] + counts[i];
      run.samples = { counts, chosen, delta, adm, offsets, nPoints: s.n_points, unit: s.unit_m,
        nTotal: offsets[counts.length], stride: s.stride, total: s.total };
    }
    return run;
  }

  // -------------------------------------------------------------------- start
  async function start() {
    const t0 = performance.now();
    const D = JSON.parse($("homenav-data").textContent);
    (D.notes || []).forEach((n) => note(n));
    if (typeof DecompressionStream === "undefined") {
      throw new Error("this browser lacks DecompressionStream (Chrome 80+, Firefox 113+, Safari 16.4+ have it)");
    }
    const M = D.map;
    const [occ, infl] = await Promise.all([inflate(M.occupied), inflate(M.inflated)]);
    const runs = await Promise.all(D.runs.map(decodeRun));
    const V = new Viewer(D, M, occ, infl, runs);
    V.build();
    api.loadMs = performance.now() - t0;
    api.readyAtMs = performance.now(); // since the navigation started: parse + inflate + first frame
    api.ready = true;
  }

  function bit(packed, i) {
    return (packed[i >> 3] >> (7 - (i & 7))) & 1;
  }

  function mapImage(M, packed, color) {
    const c = document.createElement("canvas");
    c.width = M.cols;
    c.height = M.rows;
    const ctx = c.getContext("2d");
    const img = ctx.createImageData(M.cols, M.rows);
    const rgb = [1, 3, 5].map((i) => parseInt(color.slice(i, i + 2), 16));
    for (let i = 0, n = M.rows * M.cols; i < n; i++) {
      if (bit(packed, i)) {
        img.data[4 * i] = rgb[0];
        img.data[4 * i + 1] = rgb[1];
        img.data[4 * i + 2] = rgb[2];
        img.data[4 * i + 3] = 255;
      }
    }
    ctx.putImageData(img, 0, 0);
    return c;
  }

  // -------------------------------------------------------------------- the viewer
  class Viewer {
    constructor(D, M, occ, infl, runs) {
      this.D = D;
      this.M = M;
      this.occ = occ;
      this.runs = runs;
      this.occImg = mapImage(M, occ, COLORS.occupied);
      this.inflImg = infl ? mapImage(M, infl, COLORS.inflated) : null;
      this.dt = Math.min(...runs.map((r) => r.dt_s));
      this.kMax = Math.max(0, ...runs.map((r) => Math.round((r.n_steps * r.dt_s) / this.dt)));
      this.tMax = this.kMax * this.dt;
      this.k = 0;
      this.playing = false;
      this.layers = {};
      LAYERS.forEach(([key, , on]) => (this.layers[key] = on));
      this.runOn = runs.map(() => true);
      this.pointKind = runs.length ? runs[0].point_kind : "jump points";
      this.drawn = null;
    }

    // which sample of run r is shown at slider step k (a run that ended stays at its end)
    runIndex(r, k) {
      const run = this.runs[r];
      return Math.min(run.n_steps, Math.round((k * this.dt) / run.dt_s));
    }

    build() {
      const canvas = $("map");
      this.canvas = canvas;
      this.ctx = canvas.getContext("2d");
      this.buildControls();
      this.resize();
      this.resetView();
      window.addEventListener("resize", () => { this.resize(); this.draw(); });
      this.bindMap();
      this.bindPlots();
      Object.assign(api, {
        setStep: (k) => this.setStep(k),
        kMax: this.kMax,
        dt: this.dt,
        setLayer: (name, on) => { this.layers[name] = !!on; this.syncChecks(); this.draw(); },
        setRun: (i, on) => { this.runOn[i] = !!on; this.syncChecks(); this.renderPlots(); this.draw(); },
        worldToCanvas: (x, y) => this.w2c(x, y),
        canvasToWorld: (px, py) => this.c2w(px, py),
        runIndex: (r, k) => this.runIndex(r, k),
        mapCanvas: canvas,
      });
      // live values (Object.assign would copy a getter's value once)
      Object.defineProperty(api, "step", { get: () => this.k });
      Object.defineProperty(api, "drawn", { get: () => this.drawn });
      Object.defineProperty(api, "playing", { get: () => this.playing });
      this.renderPlots();
      this.setStep(0);
    }

    buildControls() {
      const runsBox = $("runs");
      this.runChecks = this.runs.map((r, i) => {
        const lab = document.createElement("label");
        const cb = document.createElement("input");
        cb.type = "checkbox";
        cb.checked = true;
        cb.addEventListener("change", () => { this.runOn[i] = cb.checked; this.renderPlots(); this.draw(); });
        const sw = document.createElement("span");
        sw.className = "swatch";
        sw.style.background = r.color;
        const end = r.n_steps ? `${r.outcome}, ${(r.n_steps * r.dt_s).toFixed(1)} s` : `${r.outcome}, no steps`;
        lab.append(cb, sw, document.createTextNode(` ${r.label} (${end})`));
        lab.title = r.reason;
        runsBox.appendChild(lab);
        return cb;
      });
      if (this.runs.length === 1) runsBox.querySelector("legend").textContent = "run";
      else {
        const hint = document.createElement("div");
        hint.className = "hint";
        hint.textContent = "Each run's obstacles are outlined in its colour; a run that has ended holds its last moment.";
        runsBox.appendChild(hint);
      }
      const box = $("layers");
      const anySamples = this.runs.some((r) => r.samples);
      const anyPerception = this.runs.some((r) => r.perception);
      const anyWorld = this.runs.some((r) => r.world);
      this.layerChecks = {};
      LAYERS.forEach(([key, name]) => {
        // a layer nothing recorded is not offered at all (most runs sense the truth)
        if ((PERCEPTION_LAYERS.includes(key) && !anyPerception) || (key === "world" && !anyWorld)) {
          this.layers[key] = false;
          return;
        }
        const lab = document.createElement("label");
        const cb = document.createElement("input");
        cb.type = "checkbox";
        cb.checked = this.layers[key];
        cb.dataset.layer = key;
        let text = key === "points" ? this.pointKind : name;
        if (key === "samples" && !anySamples) {
          cb.disabled = true;
          cb.checked = false;
          text += " (not recorded)";
          lab.className = "disabled";
          this.layers.samples = false;
        }
        if (key === "inflated" && !this.inflImg) {
          cb.disabled = true;
          cb.checked = false;
          text += " (not given)";
          lab.className = "disabled";
          this.layers.inflated = false;
        }
        cb.addEventListener("change", () => { this.layers[key] = cb.checked; this.draw(); });
        lab.append(cb, document.createTextNode(" " + text));
        box.appendChild(lab);
        this.layerChecks[key] = cb;
      });
      const slider = $("slider");
      slider.max = String(this.kMax);
      slider.disabled = this.kMax === 0;
      slider.addEventListener("input", () => { this.pause(); this.setStep(parseInt(slider.value, 10)); });
      for (const id of ["play", "back", "fwd"]) $(id).disabled = this.kMax === 0;
      $("play").addEventListener("click", () => (this.playing ? this.pause() : this.play()));
      $("back").addEventListener("click", () => { this.pause(); this.setStep(this.k - 1); });
      $("fwd").addEventListener("click", () => { this.pause(); this.setStep(this.k + 1); });
      $("speed").addEventListener("change", () => { this.speed = parseFloat($("speed").value); this.restartClock(); });
      this.speed = 1;
      document.addEventListener("keydown", (e) => {
        if (e.target && e.target.tagName === "SELECT") return;
        if (e.key === " ") { e.preventDefault(); this.playing ? this.pause() : this.play(); }
        else if (e.key === "ArrowLeft") { this.pause(); this.setStep(this.k - 1); }
        else if (e.key === "ArrowRight") { this.pause(); this.setStep(this.k + 1); }
        else if (e.key === "Home") { this.pause(); this.setStep(0); }
        else if (e.key === "End") { this.pause(); this.setStep(this.kMax); }
      });
    }

    syncChecks() {
      this.runChecks.forEach((cb, i) => (cb.checked = this.runOn[i]));
      Object.entries(this.layerChecks).forEach(([k, cb]) => (cb.checked = this.layers[k]));
    }

    // ------------------------------------------------------------------ time
    setStep(k) {
      this.k = Math.max(0, Math.min(this.kMax, Math.round(k)));
      $("slider").value = String(this.k);
      $("time").textContent = `t = ${(this.k * this.dt).toFixed(1)} s`;
      this.draw();
      this.drawCursors();
      this.fillInfo();
    }

    play() {
      if (this.kMax === 0) return;
      if (this.k >= this.kMax) this.setStep(0);
      this.playing = true;
      $("play").innerHTML = "&#10074;&#10074; pause";
      this.restartClock();
      const tick = (now) => {
        if (!this.playing) return;
        const k = this.k0 + Math.floor(((now - this.clock0) / 1000) * this.speed / this.dt);
        if (k !== this.k) this.setStep(k);
        if (this.k >= this.kMax) { this.pause(); return; }
        requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    }

    restartClock() {
      this.clock0 = performance.now();
      this.k0 = this.k;
    }

    pause() {
      this.playing = false;
      $("play").innerHTML = "&#9654; play";
    }

    // ------------------------------------------------------------------ view
    resize() {
      const wrap = $("map-wrap");
      const [l, r, b, t] = this.D.view_m;
      const w = Math.max(300, wrap.clientWidth);
      const h = Math.min(Math.max(260, (w * (t - b)) / Math.max(r - l, 1e-9)), window.innerHeight * 0.78);
      const dpr = window.devicePixelRatio || 1;
      this.W = w;
      this.H = Math.round(h);
      // CSS size = drawing size exactly: a stretched canvas would misplace the pointer readout
      this.canvas.style.width = w + "px";
      this.canvas.style.height = this.H + "px";
      this.canvas.width = Math.round(w * dpr);
      this.canvas.height = Math.round(this.H * dpr);
      this.dpr = dpr;
      if (this.view && !this.userView) this.resetView();
      this.resizePlots();
    }

    resetView() {
      const [l, r, b, t] = this.D.view_m;
      const pad = 8;
      this.view = { cx: (l + r) / 2, cy: (b + t) / 2,
        s: Math.min((this.W - 2 * pad) / Math.max(r - l, 1e-9), (this.H - 2 * pad) / Math.max(t - b, 1e-9)) };
      this.userView = false;
    }

    w2c(x, y) {
      const v = this.view;
      return [(x - v.cx) * v.s + this.W / 2, (v.cy - y) * v.s + this.H / 2];
    }

    c2w(px, py) {
      const v = this.view;
      return [(px - this.W / 2) / v.s + v.cx, v.cy - (py - this.H / 2) / v.s];
    }

    bindMap() {
      const c = this.canvas;
      let drag = null;
      const pos = (e) => { const b = c.getBoundingClientRect(); return [e.clientX - b.left, e.clientY - b.top]; };
      c.addEventListener("mousemove", (e) => {
        const [px, py] = pos(e);
        if (drag) {
          this.view.cx = drag.cx - (px - drag.px) / this.view.s;
          this.view.cy = drag.cy + (py - drag.py) / this.view.s;
          this.userView = true;
          this.draw();
        }
        this.readout(px, py);
      });
      c.addEventListener("mousedown", (e) => {
        const [px, py] = pos(e);
        drag = { px, py, cx: this.view.cx, cy: this.view.cy };
      });
      window.addEventListener("mouseup", () => (drag = null));
      c.addEventListener("mouseleave", () => { $("readout").textContent = "\u00a0"; });
      c.addEventListener("wheel", (e) => {
        e.preventDefault();
        const [px, py] = pos(e);
        const [wx, wy] = this.c2w(px, py);
        const f = Math.exp(-e.deltaY * 0.0015);
        this.view.s = Math.max(1, Math.min(5000, this.view.s * f));
        const [nx, ny] = this.c2w(px, py);
        this.view.cx += wx - nx;
        this.view.cy += wy - ny;
        this.userView = true;
        this.draw();
      }, { passive: false });
      c.addEventListener("dblclick", () => { this.resetView(); this.draw(); });
    }

    readout(px, py) {
      const [x, y] = this.c2w(px, py);
      const M = this.M;
      const col = Math.floor((x - M.origin_xy_m[0]) / M.resolution_m);
      const row = Math.floor(M.full_rows - (y - M.origin_xy_m[1]) / M.resolution_m);
      let where = "outside the map";
      if (row >= 0 && row < M.full_rows && col >= 0 && col < M.full_cols) {
        const br = Math.floor(row / M.factor), bc = Math.floor(col / M.factor);
        const occupied = bit(this.occ, br * M.cols + bc);
        where = `cell (row ${row}, col ${col}) ${occupied ? (M.factor > 1 ? "in an occupied block" : "occupied") : "free"}`;
      }
      $("readout").textContent = `x = ${x.toFixed(2)} m, y = ${y.toFixed(2)} m \u00b7 ${where}`;
      api.lastReadout = { x, y, row, col, text: $("readout").textContent };
    }

    // ------------------------------------------------------------------ map drawing
    draw() {
      const ctx = this.ctx;
      const L = this.layers;
      ctx.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
      ctx.fillStyle = "#ffffff";
      ctx.fillRect(0, 0, this.W, this.H);
      const M = this.M;
      const [x0, y0] = this.w2c(M.left_m, M.top_m);
      const wPx = M.cols * M.factor * M.resolution_m * this.view.s;
      const hPx = M.rows * M.factor * M.resolution_m * this.view.s;
      ctx.imageSmoothingEnabled = false;
      if (L.inflated && this.inflImg) ctx.drawImage(this.inflImg, x0, y0, wPx, hPx);
      if (L.map) ctx.drawImage(this.occImg, x0, y0, wPx, hPx);
      const drawn = { k: this.k, t_s: this.k * this.dt, robots: [] };
      const on = this.runs.map((r, i) => i).filter((i) => this.runOn[i]);
      for (const i of on) this.drawStatic(this.runs[i], i);
      // each phase over every run, so that no run's obstacles cover another run's robot
      for (const phase of ["plan", "obstacles", "robot"]) {
        for (const i of on) {
          const out = this.drawDynamic(this.runs[i], i, on.length > 1, phase);
          if (phase === "robot") drawn.robots.push(out);
        }
      }
      const r0 = this.runs[on.length ? on[0] : 0];
      if (r0 && L.ends) {
        this.marker(r0.start_xy_m, "triangle", COLORS.start);
        this.marker(r0.goal_xy_m, "star", COLORS.goal);
      }
      this.drawn = drawn;
    }

    poly(xy, n, color, width, dash) {
      if (!xy || n < 2) return;
      const ctx = this.ctx;
      ctx.beginPath();
      for (let i = 0; i < n; i++) {
        const [px, py] = this.w2c(xy[2 * i], xy[2 * i + 1]);
        i ? ctx.lineTo(px, py) : ctx.moveTo(px, py);
      }
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.setLineDash(dash || []);
      ctx.lineJoin = "round";
      ctx.stroke();
      ctx.setLineDash([]);
    }

    disc(x, y, rPx, fill, stroke, lw) {
      const ctx = this.ctx;
      const [px, py] = this.w2c(x, y);
      ctx.beginPath();
      ctx.arc(px, py, rPx, 0, 2 * Math.PI);
      if (fill) { ctx.fillStyle = fill; ctx.fill(); }
      if (stroke) { ctx.strokeStyle = stroke; ctx.lineWidth = lw || 1; ctx.stroke(); }
    }

    marker(xy, shape, color) {
      const ctx = this.ctx;
      const [px, py] = this.w2c(xy[0], xy[1]);
      const s = 8;
      ctx.beginPath();
      if (shape === "triangle") {
        ctx.moveTo(px, py - s); ctx.lineTo(px + s, py + s * 0.8); ctx.lineTo(px - s, py + s * 0.8);
      } else {
        for (let i = 0; i < 10; i++) {
          const a = -Math.PI / 2 + (i * Math.PI) / 5, rr = i % 2 ? s * 0.45 : s * 1.1;
          ctx.lineTo(px + rr * Math.cos(a), py + rr * Math.sin(a));
        }
      }
      ctx.closePath();
      ctx.fillStyle = color;
      ctx.fill();
      ctx.strokeStyle = "#222";
      ctx.lineWidth = 0.8;
      ctx.stroke();
    }

    drawStatic(run, i) {
      const L = this.layers;
      if (L.world && run.world) this.cells(run.world, this.M.resolution_m, COLORS.unmapped + "dd");
      if (L.path && run.path) this.poly(run.path, run.path.length / 2, COLORS.path, 1.6, [6, 4]);
      if (L.points && run.points) {
        for (let j = 0; j < run.points.length / 2; j++) {
          this.disc(run.points[2 * j], run.points[2 * j + 1], 3.2, COLORS.points, "#ffffff", 0.8);
        }
      }
      if (L.waypoints && run.waypoints) {
        for (let j = 0; j < run.waypoints.length / 2; j++) {
          this.disc(run.waypoints[2 * j], run.waypoints[2 * j + 1], 6, null, run.color + "99", 1.2);
        }
      }
    }

    drawDynamic(run, i, several, phase) {
      const L = this.layers;
      const ctx = this.ctx;
      const j = this.runIndex(i, this.k);
      const n = run.n_steps;
      const out = { run: i, index: j, x: run.xy[2 * j], y: run.xy[2 * j + 1], theta: run.theta[j], shown: !!L.robot };
      if (phase === "plan") this.drawPlanPhase(run, j, n, out);
      if (phase === "obstacles" && run.perception) this.drawPerception(run, j);
      if (phase === "obstacles" && L.obstacles) {
        const k = run.nObstacles;
        for (let o = 0; o < k; o++) {
          const base = 2 * (j * k + o);
          const rPx = run.obstacle_radii_m[o] * this.view.s;
          this.disc(run.obstacles[base], run.obstacles[base + 1], rPx, COLORS.obstacle + "cc",
            several ? run.color : "#333", several ? 2 : 1);
        }
      }
      if (phase === "robot" && L.estimate && run.perception) {
        const e = run.perception.est;
        const rPx = Math.max(2, run.robot_radius_m * this.view.s);
        ctx.setLineDash([3, 3]);
        this.disc(e[2 * j], e[2 * j + 1], rPx, null, "#000000", 1.4);
        ctx.setLineDash([]);
      }
      if (phase === "robot" && L.robot) {
        const rPx = Math.max(2, run.robot_radius_m * this.view.s);
        this.disc(out.x, out.y, rPx, run.color, null);
        const [px, py] = this.w2c(out.x, out.y);
        ctx.beginPath();
        ctx.moveTo(px, py);
        ctx.lineTo(px + rPx * Math.cos(out.theta), py - rPx * Math.sin(out.theta));
        ctx.strokeStyle = "#ffffff";
        ctx.lineWidth = 2;
        ctx.stroke();
        if (j === n && n > 0 && run.outcome !== "reached") {
          const text = `${run.outcome} at ${(n * run.dt_s).toFixed(1)} s`;
          ctx.font = "12px system-ui, sans-serif";
          ctx.lineWidth = 3;
          ctx.strokeStyle = "#ffffffdd";
          ctx.strokeText(text, px + rPx + 4, py - rPx - 2);
          ctx.fillStyle = run.color;
          ctx.fillText(text, px + rPx + 4, py - rPx - 2);
        }
      }
      return out;
    }

    // the latest scan at or before step j: its returns, the tracks after it, the local map's marks
    drawPerception(run, j) {
      const L = this.layers;
      const P = run.perception;
      const ctx = this.ctx;
      let lo = 0, hi = P.steps.length - 1, s = -1;
      while (lo <= hi) {
        const mid = (lo + hi) >> 1;
        if (P.steps[mid] <= j) { s = mid; lo = mid + 1; } else hi = mid - 1;
      }
      if (s < 0) return;
      if (L.marks) {
        const m = P.marks;
        this.cells(m.rows.subarray(2 * m.offsets[s], 2 * m.offsets[s + 1]), P.cell, COLORS.mark + "99");
      }
      if (L.scan) {
        const g = P.points;
        ctx.fillStyle = COLORS.scan;
        for (let q = g.offsets[s]; q < g.offsets[s + 1]; q++) {
          const [px, py] = this.w2c(g.rows[2 * q] * P.unit, g.rows[2 * q + 1] * P.unit);
          ctx.fillRect(px - 1.2, py - 1.2, 2.4, 2.4);
        }
      }
      if (L.tracks) {
        const t = P.tracks;
        for (let q = t.offsets[s]; q < t.offsets[s + 1]; q++) {
          const [x, y, r, a, b, ang] = t.rows.subarray(6 * q, 6 * q + 6);
          const [px, py] = this.w2c(x, y);
          ctx.setLineDash([4, 3]);
          this.disc(x, y, Math.max(2, r * this.view.s), null, COLORS.track, 1.6);
          ctx.setLineDash([]);
          ctx.beginPath();
          ctx.ellipse(px, py, Math.max(1, a * this.view.s), Math.max(1, b * this.view.s), -ang, 0, 2 * Math.PI);
          ctx.strokeStyle = COLORS.track;
          ctx.lineWidth = 1;
          ctx.stroke();
        }
      }
    }

    cells(xy, size, color) {
      if (!xy) return;
      const ctx = this.ctx;
      const w = size * this.view.s;
      ctx.fillStyle = color;
      for (let q = 0; q < xy.length / 2; q++) {
        const [px, py] = this.w2c(xy[2 * q], xy[2 * q + 1]);
        ctx.fillRect(px - w / 2, py - w / 2, w, w);
      }
    }

    drawPlanPhase(run, j, n, out) {
      const L = this.layers;
      const ctx = this.ctx;
      if (L.trail && j > 0) this.poly(run.xy, j + 1, run.color + "aa", 2);
      if (L.samples && run.samples && j < n) this.drawSamples(run, j);
      if (L.waypoint && n > 0) {
        const w = run.waypoint_index[Math.min(j, n - 1)];
        const wx = run.waypoints[2 * w], wy = run.waypoints[2 * w + 1];
        this.disc(wx, wy, 9, null, run.color, 2.2);
        const [px, py] = this.w2c(wx, wy);
        ctx.beginPath();
        ctx.moveTo(px - 12, py); ctx.lineTo(px + 12, py); ctx.moveTo(px, py - 12); ctx.lineTo(px, py + 12);
        ctx.strokeStyle = run.color;
        ctx.lineWidth = 1;
        ctx.stroke();
        out.waypoint = [wx, wy, w];
      }
    }

    drawSamples(run, j) {
      const S = run.samples;
      const ctx = this.ctx;
      const P = S.nPoints;
      const x0 = run.xy[2 * j], y0 = run.xy[2 * j + 1];
      const chosen = S.chosen[j];
      let best = null;
      for (let s = S.offsets[j]; s < S.offsets[j + 1]; s++) {
        const pts = this.rollout(S, s, x0, y0);
        const local = s - S.offsets[j];
        if (local === chosen) { best = pts; continue; }
        this.poly(pts, P + 1, S.adm[s] ? "#6b7b8c66" : "#e0707055", 1);
      }
      if (best) this.poly(best, P + 1, "#111111", 2.6);
    }

    // rollout s as world (x, y) pairs, the robot's position first (the samples start from it);
    // stored as steps between consecutive points, planes (coordinate, point, sample)
    rollout(S, s, x0, y0) {
      const P = S.nPoints, N = S.nTotal;
      const out = new Float64Array(2 * (P + 1));
      out[0] = x0;
      out[1] = y0;
      let dx = 0, dy = 0;
      for (let p = 0; p < P; p++) {
        dx += S.delta[p * N + s];
        dy += S.delta[(P + p) * N + s];
        out[2 * p + 2] = x0 + dx * S.unit;
        out[2 * p + 3] = y0 + dy * S.unit;
      }
      return out;
    }

    // ------------------------------------------------------------------ plots
    resizePlots() {
      const dpr = window.devicePixelRatio || 1;
      for (const id of ["plot-v", "plot-w", "plot-weights"]) {
        const c = $(id);
        const w = Math.max(200, c.clientWidth);
        const h = c.clientHeight || 120;
        c.width = Math.round(w * dpr);
        c.height = Math.round(h * dpr);
        c._w = w;
        c._h = h;
        c._dpr = dpr;
      }
      if (this.plots) this.renderPlots();
    }

    renderPlots() {
      const on = this.runs.map((r, i) => i).filter((i) => this.runOn[i] && this.runs[i].n_steps > 0);
      const deg = 180 / Math.PI;
      const dashes = [[], [6, 3], [2, 2], [8, 3, 2, 3]];
      const vSeries = on.map((i) => ({ run: this.runs[i], y: this.runs[i].v, color: this.runs[i].color, dash: [] }));
      const wSeries = on.map((i) => ({ run: this.runs[i], y: this.runs[i].omega, scale: deg, color: this.runs[i].color, dash: [] }));
      const wtSeries = [];
      on.forEach((i, n) => {
        const r = this.runs[i];
        const d = on.length > 1 ? dashes[n % dashes.length] : [];
        wtSeries.push({ run: r, y: r.alpha, color: "#1f77b4", dash: d, name: "\u03b1 heading" });
        wtSeries.push({ run: r, y: r.beta, color: "#ff7f0e", dash: d, name: "\u03b2 clearance" });
        wtSeries.push({ run: r, y: r.gamma, color: "#2ca02c", dash: d, name: "\u03b3 velocity" });
      });
      this.plots = [
        this.plot($("plot-v"), vSeries, "v [m/s]", [0, null]),
        this.plot($("plot-w"), wSeries, "\u03c9 [\u00b0/s]", [null, null]),
        this.plot($("plot-weights"), wtSeries, on.length > 1 ? "weights (dash: run)" : "weights", [0, 1], true),
      ];
      this.drawCursors();
    }

    plot(c, series, label, range, legend) {
      const ctx = c.getContext("2d");
      const W = c._w, H = c._h;
      const box = { l: 46, r: W - 8, t: 16, b: H - 20 };
      let lo = range[0], hi = range[1];
      if (lo === null || hi === null) {
        let mn = Infinity, mx = -Infinity;
        for (const s of series) for (let i = 0; i < s.y.length; i++) { const v = s.y[i] * (s.scale || 1); if (v < mn) mn = v; if (v > mx) mx = v; }
        if (!isFinite(mn)) { mn = 0; mx = 1; }
        if (lo === null) lo = Math.min(mn, 0);
        if (hi === null) hi = Math.max(mx, lo + 1e-6);
        if (hi - lo < 1e-6) hi = lo + 1;
        const padY = (hi - lo) * 0.06;
        if (range[0] === null) lo -= padY;
        if (range[1] === null) hi += padY;
      }
      const T = this.tMax > 0 ? this.tMax : 1;
      const X = (t) => box.l + ((box.r - box.l) * t) / T;
      const Y = (v) => box.b - ((box.b - box.t) * (v - lo)) / (hi - lo);
      const off = document.createElement("canvas");
      off.width = c.width;
      off.height = c.height;
      const o = off.getContext("2d");
      o.setTransform(c._dpr, 0, 0, c._dpr, 0, 0);
      o.fillStyle = "#fff";
      o.fillRect(0, 0, W, H);
      o.font = "11px system-ui, sans-serif";
      o.fillStyle = "#333";
      o.strokeStyle = "#e3e3e3";
      o.lineWidth = 1;
      const yt = ticks(lo, hi, 4);
      for (const v of yt.values) {
        o.beginPath(); o.moveTo(box.l, Y(v)); o.lineTo(box.r, Y(v)); o.stroke();
        o.textAlign = "right";
        o.fillText(v.toFixed(yt.digits), box.l - 4, Y(v) + 4);
      }
      const xt = ticks(0, T, 6);
      for (const t of xt.values) {
        o.beginPath(); o.moveTo(X(t), box.t); o.lineTo(X(t), box.b); o.stroke();
        o.textAlign = t === 0 ? "left" : X(t) > box.r - 20 ? "right" : "center";
        o.fillText(t.toFixed(xt.digits) + " s", X(t), H - 6);
      }
      o.textAlign = "left";
      o.fillText(label, box.l + 2, 11);
      o.save();
      o.beginPath();
      o.rect(box.l, box.t - 1, box.r - box.l, box.b - box.t + 2);
      o.clip();
      for (const s of series) {
        const r = s.run;
        o.beginPath();
        for (let i = 0; i < s.y.length; i++) {
          const px = X(i * r.dt_s), py = Y(s.y[i] * (s.scale || 1));
          i ? o.lineTo(px, py) : o.moveTo(px, py);
        }
        o.strokeStyle = s.color;
        o.lineWidth = 1.4;
        o.setLineDash(s.dash);
        o.stroke();
      }
      o.restore();
      o.setLineDash([]);
      if (!series.length) {
        o.textAlign = "center";
        o.fillStyle = "#777";
        o.fillText(this.kMax ? "no run shown" : "no steps to plot", (box.l + box.r) / 2, (box.t + box.b) / 2);
      }
      if (legend && series.length) {
        let x = box.l + o.measureText(label).width + 18;
        for (const s of series.slice(0, 3)) {
          o.fillStyle = s.color;
          o.fillRect(x, 4, 10, 8);
          o.fillStyle = "#333";
          o.textAlign = "left";
          o.fillText(s.name, x + 13, 12);
          x += o.measureText(s.name).width + 26;
        }
      }
      return { c, off, box, X, Y, T, series, label };
    }

    drawCursors() {
      if (!this.plots) return;
      const t = this.k * this.dt;
      for (const p of this.plots) {
        const ctx = p.c.getContext("2d");
        ctx.setTransform(1, 0, 0, 1, 0, 0);
        ctx.drawImage(p.off, 0, 0);
        ctx.setTransform(p.c._dpr, 0, 0, p.c._dpr, 0, 0);
        ctx.beginPath();
        ctx.moveTo(p.X(t), p.box.t);
        ctx.lineTo(p.X(t), p.box.b);
        ctx.strokeStyle = "#d62828";
        ctx.lineWidth = 1.5;
        ctx.stroke();
      }
    }

    bindPlots() {
      for (const id of ["plot-v", "plot-w", "plot-weights"]) {
        const c = $(id);
        const at = (e) => {
          const p = this.plots.find((q) => q.c === c);
          const b = c.getBoundingClientRect();
          const px = e.clientX - b.left;
          const t = Math.max(0, Math.min(p.T, ((px - p.box.l) / (p.box.r - p.box.l)) * p.T));
          return { p, t };
        };
        let down = false;
        c.addEventListener("mousedown", (e) => { down = true; this.pause(); this.setStep(at(e).t / this.dt); });
        window.addEventListener("mouseup", () => (down = false));
        c.addEventListener("mousemove", (e) => {
          const { p, t } = at(e);
          if (down) this.setStep(t / this.dt);
          const parts = p.series.map((s) => {
            const i = Math.min(s.y.length - 1, Math.round(t / s.run.dt_s));
            const v = i >= 0 ? s.y[i] * (s.scale || 1) : NaN;
            return `${s.name ? s.name + " " : ""}${this.runs.length > 1 ? s.run.label + ": " : ""}${fmt(v)}`;
          });
          $("plot-readout").textContent = `t = ${t.toFixed(1)} s \u00b7 ${p.label}: ${parts.join(", ")}`;
        });
        c.addEventListener("mouseleave", () => { $("plot-readout").textContent = "\u00a0"; });
      }
    }

    // ------------------------------------------------------------------ numbers
    fillInfo() {
      const deg = 180 / Math.PI;
      const shown = this.runs.map((r, i) => i).filter((i) => this.runOn[i]);
      const names = ["state", "x [m]", "y [m]", "\u03b8 [\u00b0]", "v [m/s]", "\u03c9 [\u00b0/s]", "\u03b1 heading",
        "\u03b2 clearance", "\u03b3 velocity", "waypoint", "DWA samples"];
      const cols = shown.map((i) => {
        const r = this.runs[i];
        const j = this.runIndex(i, this.k);
        const n = r.n_steps;
        const ended = j === n;
        const col = [ended ? `${r.outcome}${n ? " at " + (n * r.dt_s).toFixed(1) + " s" : " (no steps)"}` : "running",
          fmt(r.xy[2 * j], 3), fmt(r.xy[2 * j + 1], 3), fmt(r.theta[j] * deg, 1)];
        if (!ended) {
          col.push(fmt(r.v[j], 3), fmt(r.omega[j] * deg, 1), fmt(r.alpha[j], 3), fmt(r.beta[j], 3), fmt(r.gamma[j], 3),
            `${r.waypoint_index[j]} of ${r.waypoints.length / 2}`);
          const S = r.samples;
          col.push(S ? `${S.counts[j]}${S.stride > 1 ? " (every " + S.stride + "th)" : ""}, chosen ${S.chosen[j] >= 0 ? "#" + S.chosen[j] : "none"}` : "not recorded");
        } else {
          for (let q = 0; q < 7; q++) col.push("-");
        }
        return { r, col };
      });
      const tbl = $("info");
      tbl.textContent = "";
      const head = document.createElement("tr");
      head.appendChild(document.createElement("th"));
      for (const { r } of cols) {
        const th = document.createElement("th");
        const sw = document.createElement("span");
        sw.className = "swatch";
        sw.style.background = r.color;
        th.append(sw, document.createTextNode(" " + r.label));
        head.appendChild(th);
      }
      tbl.appendChild(head);
      names.forEach((name, q) => {
        const tr = document.createElement("tr");
        const th = document.createElement("td");
        th.textContent = name;
        tr.appendChild(th);
        for (const { col } of cols) {
          const td = document.createElement("td");
          td.textContent = col[q];
          tr.appendChild(td);
        }
        tbl.appendChild(tr);
      });
    }
  }

  function ticks(lo, hi, n) {
    const span = hi - lo;
    if (!(span > 0)) return { values: [lo], digits: 2 };
    const raw = span / n;
    const mag = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
    const values = [];
    for (let i = Math.ceil(lo / step - 1e-9); i * step <= hi + 1e-9; i++) values.push(Math.abs(i * step) < 1e-12 ? 0 : i * step);
    let digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
    if (Math.abs(step / Math.pow(10, -digits) - Math.round(step / Math.pow(10, -digits))) > 1e-6) digits += 1;
    return { values, digits };
  }

  function fmt(v, digits) {
    if (!isFinite(v)) return "-";
    if (digits !== undefined) return v.toFixed(digits);
    const a = Math.abs(v);
    return a >= 100 ? v.toFixed(0) : a >= 10 ? v.toFixed(1) : a >= 1 ? v.toFixed(2) : v.toFixed(2);
  }

  start().catch(fail);
})();
