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

  // ---- the heatmap -------------------------------------------------------------------------

  const MAP_MARGIN = { left: 70, right: 104, top: 34, bottom: 52 };
  let mapImage = null;   // offscreen canvas of nx × ny cells
  let plotRect = null;   // [x, y, w, h] in CSS pixels

  function fitCanvas(canvas) {
    const ratio = window.devicePixelRatio || 1;
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * ratio) || canvas.height !== Math.round(h * ratio)) {
      canvas.width = Math.round(w * ratio);
      canvas.height = Math.round(h * ratio);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(ratio, 0, 0, ratio, 0, 0);
    return { ctx, w, h };
  }

  function colourRange() {
    const st = S.map.summary.stats;
    let lo = st.min;
    let hi = st.max;
    if (S.log) {
      let pos = Infinity;
      for (const v of S.map.values) if (v > 0 && v < pos) pos = v;
      lo = Number.isFinite(pos) ? Math.log10(pos) : 0;
      hi = hi > 0 ? Math.log10(hi) : lo + 1;
    }
    if (lo === null || hi === null) return [0, 1];
    if (!(hi > lo)) hi = lo + (Math.abs(lo) || 1) * 1e-6;
    return [lo, hi];
  }

  function paintImage() {
    const { values, nx, ny } = S.map;
    const lut = S.arm.colormaps[S.colormap];
    const nan = S.arm.nan_color;
    const [lo, hi] = colourRange();
    const off = document.createElement('canvas');
    off.width = nx;
    off.height = ny;
    const octx = off.getContext('2d');
    const img = octx.createImageData(nx, ny);
    const px = img.data;
    const scale = 255 / (hi - lo);
    for (let i = 0; i < nx; i++) {
      for (let j = 0; j < ny; j++) {
        let v = values[i * ny + j];
        const o = ((ny - 1 - j) * nx + i) * 4;
        if (S.log) v = v > 0 ? Math.log10(v) : NaN;
        if (Number.isNaN(v)) {
          px[o] = nan[0]; px[o + 1] = nan[1]; px[o + 2] = nan[2];
        } else {
          const c = Math.max(0, Math.min(255, Math.round((v - lo) * scale))) * 3;
          px[o] = lut[c]; px[o + 1] = lut[c + 1]; px[o + 2] = lut[c + 2];
        }
        px[o + 3] = 255;
      }
    }
    octx.putImageData(img, 0, 0);
    mapImage = off;
  }

  function axisLabel(k) {
    const a = S.map.summary.axes[k];
    const joint = S.arm.joints[S.map.summary.axis_joints[k]];
    const name = joint.name === a.name ? a.name : `${joint.name} (${a.name})`;
    return `${name} [${a.unit}]`;
  }

  // x of the centre of cell i along axis 0, y of the centre of cell j along axis 1.
  function cellX(i) { return plotRect[0] + (i + 0.5) / S.map.nx * plotRect[2]; }
  function cellY(j) { return plotRect[1] + (1 - (j + 0.5) / S.map.ny) * plotRect[3]; }
  function valueX(u) {
    const a = S.map.summary.axes[0];
    const f = a.to > a.from ? (u - a.from) / (a.to - a.from) * (S.map.nx - 1) : 0;
    return cellX(f);
  }
  function valueY(u) {
    const a = S.map.summary.axes[1];
    const f = a.to > a.from ? (u - a.from) / (a.to - a.from) * (S.map.ny - 1) : 0;
    return cellY(f);
  }

  function paintMap() {
    paintImage();
    drawMap();
  }

  function drawMap() {
    if (!S.map) return;
    const canvas = $('map');
    const { ctx, w, h } = fitCanvas(canvas);
    const s = S.map.summary;
    ctx.clearRect(0, 0, w, h);
    const pw = w - MAP_MARGIN.left - MAP_MARGIN.right;
    const ph = h - MAP_MARGIN.top - MAP_MARGIN.bottom;
    plotRect = [MAP_MARGIN.left, MAP_MARGIN.top, pw, ph];
    canvas.dataset.plot = plotRect.map((x) => x.toFixed(2)).join(',');
    canvas.dataset.dims = `${S.map.nx},${S.map.ny}`;
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(mapImage, plotRect[0], plotRect[1], pw, ph);
    ctx.strokeStyle = '#444';
    ctx.lineWidth = 1;
    ctx.strokeRect(plotRect[0] + 0.5, plotRect[1] + 0.5, pw - 1, ph - 1);

    // axes, ticks and labels
    ctx.fillStyle = '#1d232b';
    ctx.font = '12px system-ui, "DejaVu Sans", sans-serif';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    const ax = s.axes[0];
    const ay = s.axes[1];
    for (const t of niceTicks(Math.min(ax.from, ax.to), Math.max(ax.from, ax.to), 6)) {
      const x = valueX(t);
      ctx.beginPath(); ctx.moveTo(x, plotRect[1] + ph); ctx.lineTo(x, plotRect[1] + ph + 5); ctx.stroke();
      ctx.fillText(tickText(t), x, plotRect[1] + ph + 7);
    }
    ctx.font = '13px system-ui, "DejaVu Sans", sans-serif';
    ctx.fillText(axisLabel(0), plotRect[0] + pw / 2, plotRect[1] + ph + 26);
    ctx.font = '12px system-ui, "DejaVu Sans", sans-serif';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const t of niceTicks(Math.min(ay.from, ay.to), Math.max(ay.from, ay.to), 6)) {
      const y = valueY(t);
      ctx.beginPath(); ctx.moveTo(plotRect[0], y); ctx.lineTo(plotRect[0] - 5, y); ctx.stroke();
      ctx.fillText(tickText(t), plotRect[0] - 7, y);
    }
    ctx.save();
    ctx.translate(16, plotRect[1] + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.font = '13px system-ui, "DejaVu Sans", sans-serif';
    ctx.fillText(axisLabel(1), 0, 0);
    ctx.restore();

    // title
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    ctx.font = '600 14px system-ui, "DejaVu Sans", sans-serif';
    const fixed = s.set.length ? '   ' + s.set.join(', ') : '';
    ctx.fillText(`${s.name}${fixed}`, plotRect[0], 22);

    drawColourBar(ctx, w, ph);

    // the peak and the chosen cell
    if (s.peak) {
      const i = Math.floor(s.peak.index / S.map.ny);
      const j = s.peak.index % S.map.ny;
      marker(ctx, cellX(i), cellY(j), 'peak');
    }
    if (S.cell) marker(ctx, cellX(S.cell[0]), cellY(S.cell[1]), 'cell');
    showPeak();
  }

  function marker(ctx, x, y, kind) {
    ctx.save();
    if (kind === 'peak') {
      ctx.lineWidth = 3; ctx.strokeStyle = '#000';
      ctx.beginPath(); ctx.arc(x, y, 7, 0, 2 * Math.PI); ctx.stroke();
      ctx.lineWidth = 1.5; ctx.strokeStyle = '#fff';
      ctx.beginPath(); ctx.arc(x, y, 7, 0, 2 * Math.PI); ctx.stroke();
    } else {
      for (const [width, colour] of [[3.5, '#000'], [1.5, '#fff']]) {
        ctx.lineWidth = width; ctx.strokeStyle = colour;
        ctx.beginPath();
        ctx.moveTo(x - 9, y); ctx.lineTo(x - 3, y); ctx.moveTo(x + 3, y); ctx.lineTo(x + 9, y);
        ctx.moveTo(x, y - 9); ctx.lineTo(x, y - 3); ctx.moveTo(x, y + 3); ctx.lineTo(x, y + 9);
        ctx.stroke();
      }
    }
    ctx.restore();
  }

  function drawColourBar(ctx, w, ph) {
    const s = S.map.summary;
    const x = w - MAP_MARGIN.right + 16;
    const bw = 16;
    const y0 = plotRect[1];
    const lut = S.arm.colormaps[S.colormap];
    for (let k = 0; k < ph; k++) {
      const c = Math.round((1 - k / (ph - 1)) * 255) * 3;
      ctx.fillStyle = `rgb(${lut[c]},${lut[c + 1]},${lut[c + 2]})`;
      ctx.fillRect(x, y0 + k, bw, 1.5);
    }
    ctx.strokeStyle = '#444';
    ctx.strokeRect(x + 0.5, y0 + 0.5, bw - 1, ph - 1);
    const [lo, hi] = colourRange();
    ctx.fillStyle = '#1d232b';
    ctx.font = '11px system-ui, "DejaVu Sans", sans-serif';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'middle';
    // log colours: ticks at whole powers of ten where there are two or more, labelled as values
    let ticks = niceTicks(lo, hi, 5);
    if (S.log) {
      const whole = [];
      for (let e = Math.ceil(lo); e <= Math.floor(hi); e++) whole.push(e);
      if (whole.length >= 2) ticks = whole;
    }
    for (const t of ticks) {
      const y = y0 + (1 - (t - lo) / (hi - lo)) * ph;
      ctx.beginPath(); ctx.moveTo(x + bw, y); ctx.lineTo(x + bw + 4, y); ctx.stroke();
      ctx.fillText(sig(S.log ? Math.pow(10, t) : t, 3), x + bw + 6, y);
    }
    ctx.save();
    ctx.translate(w - 8, y0 + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.font = '12px system-ui, "DejaVu Sans", sans-serif';
    const label = s.name + (s.unit ? ` [${s.unit}]` : '') + (S.log ? ', log scale' : '');
    ctx.fillText(label, 0, 0);
    ctx.restore();
    // NaN's colour, where the map has any
    if (s.stats.nan_count > 0) {
      const nan = S.arm.nan_color;
      ctx.fillStyle = `rgb(${nan[0]},${nan[1]},${nan[2]})`;
      ctx.fillRect(x, y0 + ph + 12, bw, 12);
      ctx.strokeRect(x + 0.5, y0 + ph + 12.5, bw - 1, 11);
      ctx.fillStyle = '#1d232b';
      ctx.fillText('NaN', x + bw + 6, y0 + ph + 18);
    }
  }

  function describeConfig(q) {
    return q.map((v, k) => {
      const j = S.arm.joints[k];
      return `q${k + 1} = ${sig(v, 4)}${unitSuffix(j.unit)}`;
    });
  }

  function showPeak() {
    const s = S.map.summary;
    const el = $('peak');
    if (!s.peak) {
      el.textContent = 'no finite value in this map';
      el.dataset.value = '';
      return;
    }
    const at = s.axes.map((a, k) => `${a.name} = ${sig(s.peak.at[k], 4)}${unitSuffix(a.unit)}`);
    el.textContent = `peak ${sig(s.peak.value, 4)}${s.unit ? ' ' + s.unit : ''} at ${at.join(', ')}` +
      ` · ${s.stats.nan_count} NaN cell${s.stats.nan_count === 1 ? '' : 's'}`;
    el.dataset.value = String(s.peak.value);
    el.dataset.at = JSON.stringify(s.peak.at);
  }

  function cellAt(event) {
    if (!S.map || !plotRect) return null;
    const canvas = $('map');
    const r = canvas.getBoundingClientRect();
    const x = event.clientX - r.left - canvas.clientLeft;
    const y = event.clientY - r.top - canvas.clientTop;
    const i = Math.floor((x - plotRect[0]) / plotRect[2] * S.map.nx);
    const j = Math.floor((1 - (y - plotRect[1]) / plotRect[3]) * S.map.ny);
    if (i < 0 || j < 0 || i >= S.map.nx || j >= S.map.ny) return null;
    return [i, j];
  }

  function onHover(event) {
    const cell = cellAt(event);
    const tip = $('hover');
    if (!cell) { tip.hidden = true; return; }
    const v = S.map.values[cell[0] * S.map.ny + cell[1]];
    const q = configAt(cell);
    tip.textContent = `${S.map.summary.name} = ${sig(v, 4)}\n` + describeConfig(q).join('\n');
    tip.hidden = false;
    const pane = $('map-pane').getBoundingClientRect();
    let left = event.clientX - pane.left + 14;
    if (left + tip.offsetWidth > pane.width) left = event.clientX - pane.left - tip.offsetWidth - 14;
    tip.style.left = left + 'px';
    tip.style.top = (event.clientY - pane.top + 14) + 'px';
  }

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

  // ---- the arm in 3-D ----------------------------------------------------------------------

  function niceScale(largest, target) {
    if (!(largest > 0) || !Number.isFinite(largest)) return 1;
    const raw = target / largest;
    const base = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [5, 2, 1]) if (m * base <= raw) return m * base;
    return base;
  }

  function reachOf(p) {
    let r = 0;
    for (let k = 1; k < p.skeleton.length; k++) {
      const a = p.skeleton[k - 1];
      const b = p.skeleton[k];
      r += Math.hypot(b[0] - a[0], b[1] - a[1], b[2] - a[2]);
    }
    return Math.max(r, 1e-3);
  }

  function firstScale(p) {
    let largest = 0;
    for (const e of p.drmes) largest = Math.max(largest, e.semi_axes[0]);
    return niceScale(largest, 0.18 * reachOf(p));
  }

  // The part of space the view frames: the arm and its DRMEs (not the hand's DME, which can be
  // far larger) at `p`, as a centre and a radius.
  function fitOf(p) {
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    const take = (x) => { for (let k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], x[k]); hi[k] = Math.max(hi[k], x[k]); } };
    p.skeleton.forEach(take);
    for (const e of p.drmes) {
      e.axes.forEach((axis, k) => {
        for (const sign of [-1, 1]) {
          take([0, 1, 2].map((m) => e.at[m] + sign * axis[m] * e.semi_axes[k] * S.scale));
        }
      });
    }
    const centre = [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2);
    const radius = 0.5 * Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
    return { centre, radius: Math.max(radius, 0.15 * reachOf(p), 1e-3) };
  }

  function startView() {
    return S.arm.planar ? { az: 0, el: 0, zoom: 1 } : { az: 0.65, el: 0.32, zoom: 1 };
  }

  // A scale that is 1, 2 or 5 × 10^k, one step up or down.
  function stepScale(s, up) {
    const e = Math.floor(Math.log10(s) + 1e-9);
    const m = Math.round(s / Math.pow(10, e));
    const steps = [1, 2, 5, 10];
    let k = steps.indexOf(m);
    if (k < 0) k = 0;
    k += up ? 1 : -1;
    if (k < 0) return 5 * Math.pow(10, e - 1);
    return steps[k] * Math.pow(10, e);
  }

  function projector(w, h) {
    const { az, el, zoom } = S.view;
    const right = [-Math.sin(az), Math.cos(az), 0];
    const up = [-Math.sin(el) * Math.cos(az), -Math.sin(el) * Math.sin(az), Math.cos(el)];
    const c = S.fit.centre;
    const k = Math.min(w, h) / (2.25 * S.fit.radius) * zoom;
    const cx = w / 2;
    const cy = h / 2 + 10;
    const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const project = (p) => {
      const d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
      return [cx + k * dot(d, right), cy - k * dot(d, up)];
    };
    // a direction in the world as a screen vector (px per metre)
    const along = (v) => [k * dot(v, right), -k * dot(v, up)];
    return { project, along, k };
  }

  function line(ctx, pts) {
    ctx.beginPath();
    ctx.moveTo(pts[0][0], pts[0][1]);
    for (let k = 1; k < pts.length; k++) ctx.lineTo(pts[k][0], pts[k][1]);
  }

  // The outline of the image of the unit ball under the 2×3 screen map m (columns m[k]).
  function silhouette(centre, m) {
    // G = M Mᵀ, then its eigenvectors: the outline's axes.
    let a = 0, b = 0, d = 0;
    for (const col of m) { a += col[0] * col[0]; b += col[0] * col[1]; d += col[1] * col[1]; }
    const tr = (a + d) / 2;
    const disc = Math.sqrt(Math.max(0, ((a - d) / 2) ** 2 + b * b));
    const l1 = tr + disc;
    const l2 = Math.max(0, tr - disc);
    const angle = 0.5 * Math.atan2(2 * b, a - d);
    const pts = [];
    for (let t = 0; t <= 64; t++) {
      const th = t / 64 * 2 * Math.PI;
      const x = Math.sqrt(l1) * Math.cos(th);
      const y = Math.sqrt(l2) * Math.sin(th);
      pts.push([centre[0] + x * Math.cos(angle) - y * Math.sin(angle),
        centre[1] + x * Math.sin(angle) + y * Math.cos(angle)]);
    }
    return pts;
  }

  function ring(centre, u, v) {
    const pts = [];
    for (let t = 0; t <= 64; t++) {
      const th = t / 64 * 2 * Math.PI;
      pts.push([centre[0] + u[0] * Math.cos(th) + v[0] * Math.sin(th),
        centre[1] + u[1] * Math.cos(th) + v[1] * Math.sin(th)]);
    }
    return pts;
  }

  function drawEllipsoid(ctx, P, e, colour, dashed) {
    const world = [0, 1, 2].map((k) => e.at[k] + e.centre[k] * S.scale);
    const c = P.project(world);
    const m = e.axes.map((axis, k) => {
      const v = P.along(axis);
      return [v[0] * e.semi_axes[k] * S.scale, v[1] * e.semi_axes[k] * S.scale];
    });
    ctx.save();
    ctx.strokeStyle = colour;
    ctx.fillStyle = colour;
    if (dashed) ctx.setLineDash([5, 4]);
    const outline = silhouette(c, m);
    ctx.globalAlpha = dashed ? 0.06 : 0.16;
    line(ctx, outline); ctx.fill();
    ctx.globalAlpha = 0.95;
    ctx.lineWidth = 1.6;
    line(ctx, outline); ctx.stroke();
    // the principal sections, where both of their semi-axes are non-zero
    ctx.globalAlpha = 0.55;
    ctx.lineWidth = 1;
    const tiny = 1e-9 * Math.max(e.semi_axes[0], 1e-300);
    for (const [x, y] of [[0, 1], [0, 2], [1, 2]]) {
      if (e.semi_axes[x] > tiny && e.semi_axes[y] > tiny) {
        line(ctx, ring(c, m[x], m[y])); ctx.stroke();
      }
    }
    ctx.restore();
  }

  function drawGrid(ctx, P) {
    const r = S.fit.radius;
    const step = niceScale(1, r / 3);
    const c = S.fit.centre;
    const span = (x) => [Math.floor((x - 1.6 * r) / step) * step, Math.ceil((x + 1.6 * r) / step) * step];
    ctx.save();
    ctx.strokeStyle = '#e6e9ed';
    ctx.lineWidth = 1;
    if (S.arm.planar) {
      // the plane of the arm (x = 0), every `step` metres
      const [y0, y1] = span(c[1]);
      const [z0, z1] = span(c[2]);
      for (let y = y0; y <= y1 + 1e-9; y += step) { line(ctx, [P.project([0, y, z0]), P.project([0, y, z1])]); ctx.stroke(); }
      for (let z = z0; z <= z1 + 1e-9; z += step) { line(ctx, [P.project([0, y0, z]), P.project([0, y1, z])]); ctx.stroke(); }
    } else {
      // the floor (z = 0)
      const [x0, x1] = span(c[0]);
      const [y0, y1] = span(c[1]);
      for (let x = x0; x <= x1 + 1e-9; x += step) { line(ctx, [P.project([x, y0, 0]), P.project([x, y1, 0])]); ctx.stroke(); }
      for (let y = y0; y <= y1 + 1e-9; y += step) { line(ctx, [P.project([x0, y, 0]), P.project([x1, y, 0])]); ctx.stroke(); }
    }
    ctx.restore();
    return step;
  }

  function drawTriad(ctx, P, origin, axes, length, labels) {
    const o = P.project(origin);
    const colours = ['#d62728', '#2ca02c', '#1f77b4'];
    axes.forEach((a, k) => {
      const v = P.along(a);
      if (Math.hypot(v[0], v[1]) * length < 2) return; // seen end on
      ctx.save();
      ctx.strokeStyle = colours[k];
      ctx.fillStyle = colours[k];
      ctx.lineWidth = 2;
      const end = [o[0] + v[0] * length, o[1] + v[1] * length];
      line(ctx, [o, end]); ctx.stroke();
      if (labels) {
        ctx.font = '11px system-ui, "DejaVu Sans", sans-serif';
        ctx.fillText(labels[k], end[0] + 3, end[1] - 3);
      }
      ctx.restore();
    });
  }

  function drawArm() {
    const p = S.point;
    if (!p || !S.fit) return;
    const canvas = $('arm');
    const { ctx, w, h } = fitCanvas(canvas);
    ctx.clearRect(0, 0, w, h);
    const P = projector(w, h);
    const step = drawGrid(ctx, P);
    const base = p.skeleton[0];
    const r = S.fit.radius;
    drawTriad(ctx, P, base, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], 0.18 * r, ['x', 'y', 'z']);

    // the ellipsoids first, so that the arm stays visible on top
    if ($('show-dme').checked && p.hand_dme) drawEllipsoid(ctx, P, p.hand_dme, '#333', true);
    for (const e of p.drmes) drawEllipsoid(ctx, P, e, PALETTE[(e.link - 1) % PALETTE.length], false);

    // links between the joint origins, then the joints and the hand
    const pts = p.skeleton.map(P.project);
    ctx.save();
    ctx.lineCap = 'round';
    ctx.lineJoin = 'round';
    ctx.strokeStyle = '#3a4048';
    ctx.lineWidth = 6;
    line(ctx, pts); ctx.stroke();
    ctx.strokeStyle = '#8c96a2';
    ctx.lineWidth = 2.5;
    line(ctx, pts); ctx.stroke();
    ctx.restore();
    pts.slice(0, -1).forEach((pt, k) => {
      ctx.beginPath();
      ctx.arc(pt[0], pt[1], k === 0 ? 6 : 4.5, 0, 2 * Math.PI);
      ctx.fillStyle = '#fff';
      ctx.fill();
      ctx.lineWidth = 2;
      ctx.strokeStyle = '#3a4048';
      ctx.stroke();
    });
    const hand = pts[pts.length - 1];
    ctx.beginPath();
    ctx.arc(hand[0], hand[1], 6, 0, 2 * Math.PI);
    ctx.fillStyle = '#f28e2b';
    ctx.fill();
    ctx.strokeStyle = '#3a4048';
    ctx.lineWidth = 2;
    ctx.stroke();
    if (!S.arm.planar) {
      drawTriad(ctx, P, p.skeleton[p.skeleton.length - 1], p.hand_axes, 0.1 * r, null);
    }

    // the link numbers beside their ellipsoids, and the legend
    ctx.font = '12px system-ui, "DejaVu Sans", sans-serif';
    ctx.textBaseline = 'middle';
    for (const e of p.drmes) {
      const c = P.project(e.at);
      ctx.fillStyle = PALETTE[(e.link - 1) % PALETTE.length];
      ctx.fillText(String(e.link), c[0] + 8, c[1] - 10);
    }
    let y = 16;
    ctx.textAlign = 'left';
    ctx.fillStyle = '#1d232b';
    ctx.fillText((S.arm.planar ? 'side view of the y–z plane' : 'floor z = 0') +
      `, grid ${sig(step * 100, 3)} cm · drag to turn, wheel to zoom`, 10, y);
    y += 18;
    if (p.hand_singular) {
      ctx.fillStyle = '#8a1f1f';
      ctx.fillText('the hand is singular here: no DRMEs', 10, y);
      y += 18;
    }
    p.drmes.forEach((e) => {
      ctx.fillStyle = PALETTE[(e.link - 1) % PALETTE.length];
      ctx.fillRect(10, y - 5, 10, 10);
      ctx.fillStyle = '#1d232b';
      ctx.fillText(`DRME of link ${e.link}`, 26, y);
      y += 16;
    });
    if ($('show-dme').checked && p.hand_dme) {
      ctx.save();
      ctx.setLineDash([4, 3]);
      ctx.strokeStyle = '#333';
      ctx.strokeRect(10.5, y - 4.5, 9, 9);
      ctx.restore();
      ctx.fillText("hand's DME", 26, y);
    }
    drawScaleBar(ctx, P, w, h, p.unit);
  }

  function drawScaleBar(ctx, P, w, h, unit) {
    const length = S.scale * P.k; // px for one unit of the ellipsoids
    let units = 1;
    while (length * units > 0.4 * w) units /= 10;
    while (length * units < 30) units *= 10;
    const px = length * units;
    const y = h - 16;
    ctx.save();
    ctx.strokeStyle = '#1d232b';
    ctx.lineWidth = 2;
    line(ctx, [[12, y], [12 + px, y]]); ctx.stroke();
    line(ctx, [[12, y - 4], [12, y + 4]]); ctx.stroke();
    line(ctx, [[12 + px, y - 4], [12 + px, y + 4]]); ctx.stroke();
    ctx.fillStyle = '#1d232b';
    ctx.textBaseline = 'bottom';
    ctx.fillText(`${sig(units, 3)} ${unit}`, 12, y - 6);
    ctx.restore();
    $('ellipse-scale').textContent =
      `Ellipsoids: 1 ${unit} drawn as ${sig(S.scale * 100, 3)} cm`;
  }

  function bindArmView() {
    const canvas = $('arm');
    let drag = null;
    canvas.addEventListener('pointerdown', (ev) => {
      drag = { x: ev.clientX, y: ev.clientY, az: S.view.az, el: S.view.el };
      canvas.setPointerCapture(ev.pointerId);
      canvas.classList.add('dragging');
    });
    canvas.addEventListener('pointermove', (ev) => {
      if (!drag) return;
      S.view.az = drag.az - (ev.clientX - drag.x) * 0.01;
      S.view.el = Math.max(-1.55, Math.min(1.55, drag.el + (ev.clientY - drag.y) * 0.01));
      drawArm();
    });
    const end = () => { drag = null; canvas.classList.remove('dragging'); };
    canvas.addEventListener('pointerup', end);
    canvas.addEventListener('pointercancel', end);
    canvas.addEventListener('wheel', (ev) => {
      ev.preventDefault();
      S.view.zoom = Math.max(0.2, Math.min(20, S.view.zoom * Math.exp(-ev.deltaY * 0.0015)));
      drawArm();
    }, { passive: false });
    const reset = () => { S.view = startView(); if (S.point) S.fit = fitOf(S.point); drawArm(); };
    canvas.addEventListener('dblclick', reset);
    $('view-reset').addEventListener('click', reset);
    $('scale-up').addEventListener('click', () => { S.scale = stepScale(S.scale, true); drawArm(); });
    $('scale-down').addEventListener('click', () => { S.scale = stepScale(S.scale, false); drawArm(); });
    $('show-dme').addEventListener('change', drawArm);
  }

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
