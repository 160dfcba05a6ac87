// drmap explore: the heatmap (docs/explore.md#the-page): the map's image, axes in degrees (metres
// for prismatic joints), the colour bar, the peak and the hovered cell. A part of the page's
// script: the binary serves it together with arm-view.js and explore.js as one /explore.js
// (src/explore/page.rs), and explore.js calls this factory once with the page's state.
function drmapMapView(S, $, h) {
  'use strict';
  const { configAt, niceTicks, sig, tickText, unitSuffix } = h;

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

  return { cellAt, describeConfig, drawMap, fitCanvas, onHover, paintMap };
}
