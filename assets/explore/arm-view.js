// drmap explore: the arm in 3-D (docs/explore.md#the-page), drawn on a canvas by a small drawer
// of its own (docs/explore.md#choices-and-why): links between the joint origins, the hand, every
// link's DRME and the hand's DME on one stated scale; drag to turn, wheel to zoom. A part of the
// page's script, served with map-view.js and explore.js as one /explore.js (src/explore/page.rs).
function drmapArmView(S, $, h) {
  'use strict';
  const { PALETTE, fitCanvas, sig } = h;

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

  return { bindArmView, drawArm, firstScale, fitOf, startView };
}
