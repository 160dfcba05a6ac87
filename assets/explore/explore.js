// drmap explore: the page (docs/explore.md). Plain JavaScript, no library, nothing fetched but
// this server's API; in a snapshot (`drmap explore --html`) the data comes from the element
// #drmap-snapshot instead and nothing is fetched at all.
(function () {
  'use strict';

  const $ = (id) => document.getElementById(id);
  const snapEl = $('drmap-snapshot');
  const SNAP = snapEl ? JSON.parse(snapEl.textContent) : null;

  // Colours of the links' ellipsoids (Tableau 10, as the PNG pictures use).
  const PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b',
    '#e377c2', '#7f7f7f', '#bcbd22', '#17becf'];
  const RESOLUTIONS = [64, 128, 256, 512, 1024];

  const S = {
    arm: null,        // GET /api/arm
    axes: null,       // [{joint, from, to, steps}] × 2
    set: null,        // per joint: the --set text, or null for the axes
    index: 'drmm',
    link: null,
    precision: 'f32',
    backend: 'auto',
    task: null,
    colormap: 'viridis',
    log: false,
    map: null,        // {values, nx, ny, summary, npy, job, computeS, answerMs}
    cell: null,       // [i, j] chosen on the map
    point: null,      // POST /api/eval at the chosen cell
    scale: null,      // metres drawn per unit of the ellipsoids
    view: null,       // {az, el, zoom}
    fit: null,        // {centre, radius}
    mapSeq: 0,
    evalSeq: 0,
  };

  // ---- numbers -----------------------------------------------------------------------------

  function sig(v, digits) {
    if (v === null || v === undefined || Number.isNaN(v)) return 'NaN';
    if (v === 0 || !Number.isFinite(v)) return String(v);
    const e = Math.floor(Math.log10(Math.abs(v)));
    if (e >= -3 && e < digits) {
      return v.toFixed(Math.max(0, digits - 1 - e));
    }
    return v.toExponential(digits - 1);
  }

  function niceTicks(lo, hi, count) {
    if (!(hi > lo)) return [lo];
    const raw = (hi - lo) / count;
    const base = Math.pow(10, Math.floor(Math.log10(raw)));
    const step = [1, 2, 2.5, 5, 10].map((m) => m * base).find((s) => s >= raw) || raw;
    const ticks = [];
    for (let t = Math.ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step) {
      ticks.push(Math.abs(t) < step * 1e-9 ? 0 : t);
    }
    return ticks;
  }

  function tickText(t) {
    const s = Number(t.toPrecision(6));
    return String(s);
  }

  function unitSuffix(unit) {
    return unit === 'deg' ? '°' : ' ' + unit;
  }

  // ---- talking to the server (or to the snapshot) ------------------------------------------

  async function answer(response) {
    if (response.ok) return response;
    let message = response.status + ' ' + response.statusText;
    try {
      const body = await response.json();
      if (body && body.error) message = body.error;
    } catch (e) { /* not JSON */ }
    throw new Error(message);
  }

  async function getArm(task) {
    if (SNAP) return SNAP.arm;
    const r = await answer(await fetch('/api/arm' + (task ? '?task=' + encodeURIComponent(task) : '')));
    return r.json();
  }

  async function postMap(body) {
    if (SNAP) {
      const npy = base64Bytes(SNAP.map.npy);
      return { npy: npy.buffer, summary: SNAP.map.summary };
    }
    const r = await answer(await fetch('/api/map', {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
    }));
    const summary = JSON.parse(r.headers.get('X-Drmap-Map'));
    return { npy: await r.arrayBuffer(), summary };
  }

  async function postEval(q, cell) {
    if (SNAP) return snapshotPoint(cell);
    const body = { q };
    if (!S.arm.planar) body.task = S.task;
    const r = await answer(await fetch('/api/eval', {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
    }));
    return r.json();
  }

  function base64Bytes(text) {
    const bin = atob(text);
    const out = new Uint8Array(bin.length);
    for (let k = 0; k < bin.length; k++) out[k] = bin.charCodeAt(k);
    return out;
  }

  // The values of an NPY file (format 1.0, little-endian f4 or f8, C order).
  function parseNpy(buffer) {
    const bytes = new Uint8Array(buffer);
    if (bytes[0] !== 0x93 || String.fromCharCode(...bytes.slice(1, 6)) !== 'NUMPY') {
      throw new Error('the answer is not an NPY file');
    }
    const len = bytes[8] | (bytes[9] << 8);
    const header = new TextDecoder().decode(bytes.slice(10, 10 + len));
    const descr = /'descr':\s*'([^']+)'/.exec(header)[1];
    const shape = /'shape':\s*\(([^)]*)\)/.exec(header)[1].split(',')
      .map((s) => s.trim()).filter((s) => s).map(Number);
    const offset = 10 + len;
    const values = descr === '<f4' ? new Float32Array(buffer, offset)
      : descr === '<f8' ? new Float64Array(buffer, offset) : null;
    if (!values) throw new Error('unexpected NPY type ' + descr);
    return { values, shape };
  }

  // ---- the snapshot's grid -----------------------------------------------------------------

  let GRID = null;
  function snapshotGrid() {
    if (GRID) return GRID;
    const g = SNAP.grid;
    GRID = {
      rows: g.rows, cols: g.cols, links: g.links, K: g.skeleton, columns: g.columns, unit: g.unit,
      values: new Float64Array(base64Bytes(g.values).buffer),
      shapes: new Float32Array(base64Bytes(g.shapes).buffer),
      singular: base64Bytes(g.hand_singular),
    };
    return GRID;
  }

  function nearest(list, i) {
    let best = 0;
    for (let k = 1; k < list.length; k++) {
      if (Math.abs(list[k] - i) < Math.abs(list[best] - i)) best = k;
    }
    return best;
  }

  // The snapped cell of the grid nearest to map cell [i, j], in map indices.
  function snapCell(cell) {
    const g = snapshotGrid();
    return [g.rows[nearest(g.rows, cell[0])], g.cols[nearest(g.cols, cell[1])]];
  }

  // What POST /api/eval answers, from the grid, at map cell `cell` (a grid cell).
  function snapshotPoint(cell) {
    const g = snapshotGrid();
    const gi = nearest(g.rows, cell[0]);
    const gj = nearest(g.cols, cell[1]);
    const c = gi * g.cols.length + gj;
    const ncol = g.columns.length;
    const values = Array.from(g.values.subarray(c * ncol, (c + 1) * ncol));
    const per = g.K * 3 + 9 + 9 * (g.links.length + 1);
    const f = g.shapes.subarray(c * per, (c + 1) * per);
    let at = 0;
    const take = (k) => { const v = Array.from(f.subarray(at, at + k)); at += k; return v; };
    const skeleton = [];
    for (let k = 0; k < g.K; k++) skeleton.push(take(3));
    const handAxes = [take(3), take(3), take(3)];
    const n = S.arm.n;
    const shape = (link, point) => {
      const cols = [take(3), take(3), take(3)];
      if (cols.some((col) => col.some((x) => Number.isNaN(x)))) return null;
      const semi = cols.map((col) => Math.hypot(col[0], col[1], col[2]));
      const axes = cols.map((col, k) => semi[k] > 0 ? col.map((x) => x / semi[k]) : [0, 0, 0]);
      return { link, centre: [0, 0, 0], axes, semi_axes: semi, at: point };
    };
    const drmes = [];
    for (const link of g.links) {
      const s = shape(link, skeleton[g.K - n + link - 1]);
      if (s) drmes.push(s);
    }
    const handDme = shape(n, skeleton[g.K - 1]);
    return {
      q: configAt(cell), columns: g.columns, values: values.map((v) => Number.isNaN(v) ? null : v),
      skeleton, hand_axes: handAxes, hand_singular: g.singular[c] === 1, drmes,
      hand_dme: handDme, unit: g.unit,
    };
  }

  // ---- the job -----------------------------------------------------------------------------

  function jobBody() {
    const body = {
      axes: S.axes.map((a) => `q${a.joint + 1}=${a.from}:${a.to}:${a.steps}`),
      set: [],
      index: S.index,
      precision: S.precision,
      backend: S.backend,
    };
    S.set.forEach((text, k) => { if (text !== null) body.set.push(`q${k + 1}=${text}`); });
    const info = S.arm.indices.find((x) => x.name === S.index);
    if (info && info.per_link) body.link = S.link;
    if (!S.arm.planar) body.task = S.task;
    return body;
  }

  // The newest request wins: while one map is computed, later changes only replace the one
  // waiting, which is sent when the answer comes; the ones it replaced are never sent.
  let inflight = false;
  let pending = null;

  function requestMap() {
    if (SNAP) return;
    pending = { body: jobBody(), t0: performance.now() };
    $('busy').hidden = false;
    document.body.dataset.busy = '1';
    if (!inflight) sendNext();
  }

  async function sendNext() {
    const job = pending;
    pending = null;
    inflight = true;
    try {
      const t = performance.now();
      const m = await postMap(job.body);
      const answerMs = performance.now() - t;
      showMap(m, job, answerMs);
      clearError();
    } catch (e) {
      showError(e.message);
    } finally {
      inflight = false;
      if (pending) {
        sendNext();
      } else {
        $('busy').hidden = true;
        document.body.dataset.busy = '0';
      }
    }
  }

  function showMap(m, job, answerMs) {
    const parsed = parseNpy(m.npy);
    const [nx, ny] = parsed.shape;
    const axesChanged = !S.map || S.map.nx !== nx || S.map.ny !== ny ||
      S.map.summary.axis_joints.join() !== m.summary.axis_joints.join() ||
      S.map.summary.axes.map((a) => a.from + ':' + a.to).join() !== m.summary.axes.map((a) => a.from + ':' + a.to).join();
    S.map = { values: parsed.values, nx, ny, summary: m.summary, npy: m.npy, job: job.body, answerMs };
    const moved = axesChanged || !S.cell;
    if (moved) {
      const peak = m.summary.peak;
      S.cell = peak ? [Math.floor(peak.index / ny), peak.index % ny] : [nx >> 1, ny >> 1];
      if (SNAP) S.cell = snapCell(S.cell);
    }
    const t = performance.now();
    paintMap();
    const paintMs = performance.now() - t;
    showTiming(m.summary, answerMs, paintMs);
    updateDownloads();
    S.mapSeq += 1;
    document.body.dataset.mapSeq = String(S.mapSeq);
    document.body.dataset.job = JSON.stringify(job.body);
    document.body.dataset.latencyMs = String(performance.now() - job.t0);
    document.body.dataset.ready = '1';
    // a new grid starts at its peak, framed anew; a slider keeps the cell and the frame
    choose(S.cell, moved);
  }

  function showTiming(summary, answerMs, paintMs) {
    const cells = summary.shape[0] === summary.shape[1]
      ? summary.shape[0] + '²' : summary.shape.join('×');
    let text = `${cells} in ${Math.round(summary.compute_s * 1000)} ms, ${summary.backend} ${summary.precision}`;
    if (answerMs !== undefined) text += ` · answered in ${Math.round(answerMs)} ms, drawn in ${Math.round(paintMs)} ms`;
    if (SNAP) text += ' (when the snapshot was made)';
    $('timing').textContent = text;
  }

  function showError(message) {
    $('error').textContent = message;
    $('error').hidden = false;
  }

  function clearError() {
    $('error').hidden = true;
  }

  // ---- configurations of the slice ---------------------------------------------------------

  function axisValue(axis, k) {
    if (k + 1 === axis.steps && axis.steps > 1) return axis.to;
    const spacing = axis.steps > 1 ? (axis.to - axis.from) / (axis.steps - 1) : 0;
    return axis.from + k * spacing;
  }

  // Every joint at map cell [i, j], as the server's slice computes it (degrees or metres).
  function configAt(cell) {
    const s = S.map.summary;
    const u = s.axes.map((a, k) => axisValue(a, cell[k]));
    return s.joints.map((j) => {
      let sum = 0;
      u.forEach((x, k) => { sum += x * j.gain[k]; });
      return j.constant + sum;
    });
  }

  // ---- the heatmap (map-view.js) ----------------------------------------------------------

  const { cellAt, describeConfig, drawMap, fitCanvas, onHover, paintMap } =
    drmapMapView(S, $, { configAt, niceTicks, sig, tickText, unitSuffix });

  // ---- the chosen configuration ------------------------------------------------------------

  let evalToken = 0;
  async function choose(cell, refit) {
    if (SNAP) cell = snapCell(cell);
    S.cell = cell;
    drawMap();
    const q = configAt(cell);
    const token = ++evalToken;
    try {
      const p = await postEval(q, cell);
      if (token !== evalToken) return; // a newer choice is on its way
      S.point = p;
      if (S.scale === null) S.scale = firstScale(p);
      if (S.fit === null || refit) S.fit = fitOf(p);
      drawArm();
      showPanel();
      S.evalSeq += 1;
      document.body.dataset.evalSeq = String(S.evalSeq);
    } catch (e) {
      showError(e.message);
    }
  }

  function showPanel() {
    const p = S.point;
    const config = $('config');
    config.textContent = describeConfig(p.q).join(',  ');
    config.dataset.q = JSON.stringify(p.q);
    const shown = S.map ? S.map.summary.name : '';
    const body = $('values').tBodies[0];
    body.textContent = '';
    p.columns.forEach((name, k) => {
      const v = p.values[k];
      const tr = document.createElement('tr');
      if (name === shown) tr.className = 'shown';
      const a = document.createElement('td');
      a.textContent = name;
      const b = document.createElement('td');
      b.className = 'v';
      b.dataset.column = name;
      b.dataset.value = v === null ? 'NaN' : String(v);
      if (name === 'within_limits') {
        b.textContent = v === 1 ? 'yes' : 'no';
      } else {
        b.textContent = v === null ? 'NaN' : sig(v, 4);
        const unit = S.arm.units[name];
        if (unit) {
          const u = document.createElement('span');
          u.className = 'unit';
          u.textContent = unit;
          b.appendChild(u);
        }
      }
      tr.append(a, b);
      body.appendChild(tr);
    });
  }

  // ---- the arm in 3-D (arm-view.js) ---------------------------------------------------------

  const { bindArmView, drawArm, firstScale, fitOf, startView } =
    drmapArmView(S, $, { PALETTE, fitCanvas, sig });

  // ---- downloads ---------------------------------------------------------------------------

  let npyUrl = null;
  function updateDownloads() {
    if (npyUrl) URL.revokeObjectURL(npyUrl);
    npyUrl = URL.createObjectURL(new Blob([S.map.npy], { type: 'application/octet-stream' }));
    const a = $('download-npy');
    a.href = npyUrl;
    a.download = `${S.map.summary.name}.npy`;
    const b = $('download-png');
    b.download = `${S.map.summary.name}.png`;
    if (SNAP) b.href = 'data:image/png;base64,' + SNAP.map.png;
  }

  async function downloadPng(ev) {
    if (SNAP) return; // the link holds the picture
    ev.preventDefault();
    try {
      const body = Object.assign({}, S.map.job, { colormap: S.colormap, log: S.log });
      const r = await answer(await fetch('/api/png', {
        method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(body),
      }));
      const url = URL.createObjectURL(await r.blob());
      const a = document.createElement('a');
      a.href = url;
      a.download = `${S.map.summary.name}.png`;
      document.body.appendChild(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(url), 10000);
    } catch (e) {
      showError(e.message);
    }
  }

  // ---- controls ----------------------------------------------------------------------------

  function option(select, value, text) {
    const o = document.createElement('option');
    o.value = String(value);
    o.textContent = text === undefined ? String(value) : text;
    select.appendChild(o);
  }

  // `q4`, or `q4 joint4` for a URDF joint named `panda_joint4` (the prefix every joint's name
  // shares is left out).
  function jointText(k) {
    const names = S.arm.joints.map((j) => j.name);
    const j = S.arm.joints[k];
    if (j.name === `q${k + 1}`) return j.name;
    let prefix = names[0];
    for (const n of names) while (!n.startsWith(prefix)) prefix = prefix.slice(0, -1);
    prefix = prefix.slice(0, prefix.lastIndexOf('_') + 1); // whole words only
    const short = j.name.slice(prefix.length) || j.name;
    return `q${k + 1} ${short}`;
  }

  function fillIndex() {
    const sel = $('index');
    sel.textContent = '';
    for (const x of S.arm.indices) option(sel, x.name);
    if (!S.arm.indices.some((x) => x.name === S.index)) S.index = S.arm.indices[0].name;
    sel.value = S.index;
    fillLink();
  }

  function fillLink() {
    const info = S.arm.indices.find((x) => x.name === S.index);
    const sel = $('link');
    sel.textContent = '';
    $('link-label').hidden = !info.per_link;
    if (!info.per_link) return;
    for (const l of info.links) option(sel, l, l === S.arm.n ? `${l} (hand)` : String(l));
    if (!info.links.includes(S.link)) S.link = info.links[(info.links.length - 1) >> 1];
    sel.value = String(S.link);
  }

  function fillAxes() {
    for (const k of [0, 1]) {
      const sel = $(`axis${k}-joint`);
      sel.textContent = '';
      S.arm.joints.forEach((j, m) => option(sel, m, jointText(m)));
      sel.value = String(S.axes[k].joint);
      $(`axis${k}-from`).value = String(S.axes[k].from);
      $(`axis${k}-to`).value = String(S.axes[k].to);
    }
    const res = $('resolution');
    res.textContent = '';
    const steps = S.axes.map((a) => a.steps);
    const list = RESOLUTIONS.slice();
    const same = steps[0] === steps[1];
    if (!same || !list.includes(steps[0])) option(res, 'custom', `${steps[0]} × ${steps[1]}`);
    for (const r of list) option(res, r, `${r}²`);
    res.value = same && list.includes(steps[0]) ? String(steps[0]) : 'custom';
  }

  function fillJoints() {
    const box = $('joints');
    box.textContent = '';
    S.arm.joints.forEach((j, k) => {
      if (S.set[k] === null) return;
      const row = document.createElement('div');
      row.className = 'joint-row';
      const name = document.createElement('span');
      name.className = 'name';
      name.textContent = jointText(k);
      name.title = `${j.name} [${j.unit}]` + (j.limits ? `, limits ${sig(j.limits[0], 4)} … ${sig(j.limits[1], 4)}` : ', continuous');
      const slider = document.createElement('input');
      slider.type = 'range';
      slider.id = `joint${k}-slider`;
      // whole degrees (millimetres) within the range, so that a slider's values are round
      const grain = j.unit === 'deg' ? 1 : 1000;
      let lo = Math.ceil(j.range[0] * grain - 1e-9) / grain;
      let hi = Math.floor(j.range[1] * grain + 1e-9) / grain;
      if (!(hi > lo)) { lo = j.range[0]; hi = j.range[1]; }
      slider.min = String(lo);
      slider.max = String(hi);
      slider.step = String(1 / grain);
      const text = document.createElement('input');
      text.type = 'text';
      text.id = `joint${k}-text`;
      text.value = S.set[k];
      text.setAttribute('aria-label', `${j.name} value or expression`);
      const number = Number(S.set[k]);
      if (Number.isFinite(number) && S.set[k].trim() !== '') {
        slider.value = String(number);
      } else {
        row.classList.add('expr');
        slider.value = String((j.range[0] + j.range[1]) / 2);
      }
      slider.addEventListener('input', () => {
        S.set[k] = slider.value;
        text.value = slider.value;
        row.classList.remove('expr');
        requestMap();
      });
      text.addEventListener('change', () => {
        const t = text.value.trim();
        if (t === '') { text.value = S.set[k]; return; }
        S.set[k] = t;
        const v = Number(t);
        if (Number.isFinite(v)) { slider.value = String(v); row.classList.remove('expr'); } else { row.classList.add('expr'); }
        requestMap();
      });
      row.append(name, slider, text);
      box.appendChild(row);
    });
  }

  function setAxisJoint(k, joint) {
    const other = 1 - k;
    const old = S.axes[k].joint;
    if (joint === old) return;
    if (S.axes[other].joint === joint) {
      // the two axes trade places
      S.axes[other].joint = old;
      const [f, t] = [S.axes[other].from, S.axes[other].to];
      S.axes[other].from = S.axes[k].from; S.axes[other].to = S.axes[k].to;
      S.axes[k].from = f; S.axes[k].to = t;
    } else {
      // the old axis joint is fixed where the chosen configuration has it
      const keep = S.point ? S.point.q[old] : 0;
      S.set[old] = String(Number(keep.toPrecision(6)));
      S.set[joint] = null;
      const r = S.arm.joints[joint].range;
      S.axes[k].from = r[0];
      S.axes[k].to = r[1];
    }
    S.axes[k].joint = joint;
    // expressions that named the axis that left no longer hold: they fall back to numbers
    S.set = S.set.map((t, m) => {
      if (t === null) return null;
      if (Number.isFinite(Number(t))) return t;
      const q = S.point ? S.point.q[m] : 0;
      return String(Number(q.toPrecision(6)));
    });
    S.cell = null;
    fillAxes();
    fillJoints();
    requestMap();
  }

  function bindControls() {
    $('index').addEventListener('change', (ev) => { S.index = ev.target.value; fillLink(); requestMap(); });
    $('link').addEventListener('change', (ev) => { S.link = Number(ev.target.value); requestMap(); });
    $('precision').addEventListener('change', (ev) => { S.precision = ev.target.value; requestMap(); });
    $('backend').addEventListener('change', (ev) => { S.backend = ev.target.value; requestMap(); });
    $('task').addEventListener('change', async (ev) => {
      S.task = ev.target.value;
      try {
        const arm = await getArm(S.task);
        S.arm = arm;
        showArmName();
        fillIndex();
        requestMap();
      } catch (e) { showError(e.message); }
    });
    $('resolution').addEventListener('change', (ev) => {
      if (ev.target.value === 'custom') return;
      const n = Number(ev.target.value);
      S.axes.forEach((a) => { a.steps = n; });
      S.cell = null;
      requestMap();
    });
    for (const k of [0, 1]) {
      $(`axis${k}-joint`).addEventListener('change', (ev) => setAxisJoint(k, Number(ev.target.value)));
      for (const end of ['from', 'to']) {
        $(`axis${k}-${end}`).addEventListener('change', (ev) => {
          const v = Number(ev.target.value);
          if (!Number.isFinite(v) || ev.target.value.trim() === '') { ev.target.value = String(S.axes[k][end]); return; }
          S.axes[k][end] = v;
          S.cell = null;
          requestMap();
        });
      }
    }
    $('colormap').addEventListener('change', (ev) => { S.colormap = ev.target.value; paintMap(); });
    $('log').addEventListener('change', (ev) => { S.log = ev.target.checked; paintMap(); });
    const map = $('map');
    map.addEventListener('mousemove', onHover);
    map.addEventListener('mouseleave', () => { $('hover').hidden = true; });
    // a click frames the arm anew where it is (a slider keeps the frame, so that the arm is seen to move)
    map.addEventListener('click', (ev) => { const c = cellAt(ev); if (c) choose(c, true); });
    $('download-png').addEventListener('click', downloadPng);
    window.addEventListener('resize', () => { drawMap(); drawArm(); });
  }

  function showArmName() {
    $('arm-name').textContent = `· ${S.arm.name} (${S.arm.n} joints${S.arm.planar ? ', planar' : ', ' + S.arm.task + ' task'})`;
  }

  async function main() {
    try {
      S.arm = await getArm(null);
    } catch (e) {
      showError('cannot read the arm: ' + e.message);
      return;
    }
    const st = S.arm.start;
    S.axes = st.axes.map((a) => Object.assign({}, a));
    S.set = st.set.slice();
    S.index = st.index;
    S.link = st.link;
    S.precision = st.precision;
    S.backend = st.backend;
    S.task = S.arm.task;
    S.view = startView();
    showArmName();
    document.title = `drmap explore · ${S.arm.name}`;
    const cm = $('colormap');
    for (const name of Object.keys(S.arm.colormaps)) option(cm, name);
    cm.value = S.colormap;
    const task = $('task');
    for (const t of S.arm.tasks) option(task, t);
    task.value = S.task;
    $('task-label').hidden = S.arm.tasks.length < 2;
    $('precision').value = S.precision;
    $('backend').value = S.backend;
    fillIndex();
    fillAxes();
    fillJoints();
    bindControls();
    bindArmView();
    if (SNAP) {
      $('snapshot-note').hidden = false;
      for (const id of ['map-controls', 'axis-controls', 'joint-controls']) $(id).disabled = true;
      const m = await postMap(null);
      showMap(m, { body: jobBody(), t0: performance.now() }, undefined);
    } else {
      requestMap();
    }
  }

  main();
})();
