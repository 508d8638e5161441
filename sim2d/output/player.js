"use strict";
// The player the HTML replay and the live page share: it draws one period of a run on a canvas.
// A scene S holds the world (walls, obstacles, boundaries, landmarks, region, density, radius and
// each robot's radii, sensing ranges and teams, ranges, colours, title); a source R holds the
// rows: R.n(r), R.has(r), R.x(r, i), R.y(r, i),
// R.heading(r, i), R.state(r, i) (0 absent, 1 alive, 2 failed), R.target(r, i) ([x, y] or null),
// R.links(r, f) (f(i, j) for each link), R.ranges(r, i) (readings or null), R.cells(r) (edges
// x0, y0, x1, y1 or null) and R.metrics(r) ([name, value] pairs).
function Player(canvas, S, R) {
  const ctx = canvas.getContext("2d");
  const self = { zoom: 1, panX: 0, panY: 0, cx: S.centre[0], cy: S.centre[1], view: S.span, labels: false };
  function scale() { return self.zoom * Math.min(canvas.width, canvas.height) / self.view; }
  function radius(i) { return S.radii && i < S.radii.length ? S.radii[i] : S.radius; }
  function sensing(i) { return S.sensing_ranges && i < S.sensing_ranges.length ? S.sensing_ranges[i] : S.sensing_range; }
  function colour(i) { return S.colours[(S.teams && i < S.teams.length ? S.teams[i] : i) % S.colours.length]; }
  function sx(x) { return canvas.width / 2 + self.panX + (x - self.cx) * scale(); }
  function sy(y) { return canvas.height / 2 + self.panY - (y - self.cy) * scale(); }
  self.toWorld = (px, py) => [self.cx + (px - canvas.width / 2 - self.panX) / scale(),
                              self.cy - (py - canvas.height / 2 - self.panY) / scale()];
  self.toScreen = (x, y) => [sx(x), sy(y)];
  self.robotAt = (k, px, py) => {  // the robot whose disc holds the pixel, or -1
    const n = R.n(k);
    for (let i = n - 1; i >= 0; i--) {
      if (R.state(k, i) === 0) continue;
      if (Math.hypot(sx(R.x(k, i)) - px, sy(R.y(k, i)) - py) <= Math.max(4, radius(i) * scale())) return i;
    }
    return -1;
  };
  self.frameView = (k, follow) => {  // the whole run, or a window of the team's size on the alive robots
    if (!follow) { self.cx = S.centre[0]; self.cy = S.centre[1]; self.view = S.span; return; }
    let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    for (let i = 0; i < R.n(k); i++) {
      if (R.state(k, i) !== 1) continue; const x = R.x(k, i), y = R.y(k, i);
      x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y);
    }
    if (x0 <= x1) { self.cx = (x0 + x1) / 2; self.cy = (y0 + y1) / 2; } self.view = S.window;
  };
  function line(pts) { ctx.beginPath(); pts.forEach((p, i) => i ? ctx.lineTo(sx(p[0]), sy(p[1])) : ctx.moveTo(sx(p[0]), sy(p[1]))); }
  function disc(x, y, radius, fill, stroke) {
    ctx.beginPath(); ctx.arc(sx(x), sy(y), radius * scale(), 0, 2 * Math.PI);
    if (fill) { ctx.fillStyle = fill; ctx.fill(); } if (stroke) { ctx.strokeStyle = stroke; ctx.stroke(); }
  }
  function world(on) {
    if (on.region && S.density) for (const b of S.density) {
      const g = ctx.createRadialGradient(sx(b.at[0]), sy(b.at[1]), 0, sx(b.at[0]), sy(b.at[1]), 2 * b.sigma * scale());
      g.addColorStop(0, "rgba(27,120,55," + Math.min(0.5, 0.1 * b.weight) + ")"); g.addColorStop(1, "rgba(27,120,55,0)");
      ctx.fillStyle = g; ctx.fillRect(0, 0, canvas.width, canvas.height);
    }
    if (on.region && S.region) { ctx.strokeStyle = "#1b7837"; ctx.lineWidth = 1.5; ctx.setLineDash([2, 3]); for (const ring of S.region) { line(ring); ctx.stroke(); } ctx.setLineDash([]); }
    ctx.lineWidth = 2.5; ctx.strokeStyle = "#404040";
    for (const w of S.walls) { line(w); ctx.stroke(); }
    for (const b of S.boundaries) { ctx.strokeStyle = "#8c510a"; ctx.lineWidth = 3; ctx.setLineDash(b.solid ? [] : [6, 4]); line(b.points); ctx.stroke(); }
    ctx.setLineDash([]); ctx.fillStyle = "#bfbfbf";
    for (const o of S.obstacles) { line(o); ctx.closePath(); ctx.fill(); }
    for (const m of S.landmarks) { ctx.fillStyle = "#d62728"; ctx.font = "12px sans-serif"; ctx.fillText("\u2605 " + m.name, sx(m.at[0]) - 5, sy(m.at[1]) + 4); }
  }
  function scaleBar() {  // a round length near a seventh of the canvas, bottom left
    const want = canvas.width / 7 / scale(), p = Math.pow(10, Math.floor(Math.log10(want)));
    const len = [1, 2, 5, 10].map(m => m * p).filter(v => v <= want).pop() || p, px = len * scale();
    const x = 12, y = canvas.height - 14;
    ctx.strokeStyle = "#222"; ctx.lineWidth = 2; ctx.beginPath(); ctx.moveTo(x, y - 4); ctx.lineTo(x, y); ctx.lineTo(x + px, y); ctx.lineTo(x + px, y - 4); ctx.stroke();
    ctx.fillStyle = "#222"; ctx.font = "11px sans-serif"; ctx.fillText((+len.toPrecision(3)) + " m", x + px + 5, y);
  }
  self.draw = (k, on) => {  // on: which overlays (links, trails, comm, sensing, targets, rays, cells, region)
    const started = performance.now(), n = R.n(k);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    world(on);
    const cells = on.cells ? R.cells(k) : null;
    if (cells) { ctx.beginPath(); ctx.strokeStyle = "rgba(27,120,55,0.6)"; ctx.lineWidth = 1; for (let e = 0; e < cells.length; e += 4) { ctx.moveTo(sx(cells[e]), sy(cells[e + 1])); ctx.lineTo(sx(cells[e + 2]), sy(cells[e + 3])); } ctx.stroke(); }
    if (on.trails) {
      ctx.lineWidth = 1.2;
      for (let i = 0; i < n; i++) {
        ctx.beginPath(); let going = false;
        for (let r = Math.max(0, k - 40); r <= k; r++) {
          if (!R.has(r) || i >= R.n(r) || R.state(r, i) === 0) { going = false; continue; }
          const x = sx(R.x(r, i)), y = sy(R.y(r, i)); if (going) ctx.lineTo(x, y); else { ctx.moveTo(x, y); going = true; }
        }
        ctx.strokeStyle = colour(i) + "99"; ctx.stroke();
      }
    }
    if (on.links) {
      ctx.beginPath(); ctx.strokeStyle = "rgba(80,80,80,0.4)"; ctx.lineWidth = 0.8;
      R.links(k, (i, j) => { ctx.moveTo(sx(R.x(k, i)), sy(R.y(k, i))); ctx.lineTo(sx(R.x(k, j)), sy(R.y(k, j))); });
      ctx.stroke();
    }
    for (let i = 0; i < n; i++) {
      const s = R.state(k, i); if (s === 0) continue;
      const r = Math.max(2, radius(i) * scale());
      const x = R.x(k, i), y = R.y(k, i), a = R.heading(k, i), px = sx(x), py = sy(y);
      ctx.lineWidth = 0.8;
      if (on.comm) disc(x, y, S.comm_range, null, "rgba(128,128,128,0.35)");
      if (on.sensing && sensing(i)) disc(x, y, sensing(i), "rgba(27,120,55,0.08)", "rgba(27,120,55,0.3)");
      const rays = on.rays && S.rays ? R.ranges(k, i) : null;
      if (rays) {
        ctx.beginPath(); ctx.strokeStyle = "rgba(214,39,40,0.45)"; ctx.lineWidth = 0.7;
        const m = rays.length, full = S.rays.fov >= 2 * Math.PI - 1e-6;
        for (let q = 0; q < m; q++) {
          const b = a + (full ? 2 * Math.PI * q / m : (m > 1 ? -S.rays.fov / 2 + S.rays.fov * q / (m - 1) : 0));
          const d = Number.isFinite(rays[q]) ? rays[q] : S.rays.max_range;
          ctx.moveTo(px, py); ctx.lineTo(sx(x + d * Math.cos(b)), sy(y + d * Math.sin(b)));
        }
        ctx.stroke();
      }
      ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fillStyle = s === 1 ? colour(i) : "#999"; ctx.fill();
      ctx.lineWidth = 0.6; ctx.strokeStyle = "#000"; ctx.stroke();
      ctx.beginPath(); ctx.moveTo(px, py); ctx.lineTo(px + 1.6 * r * Math.cos(a), py - 1.6 * r * Math.sin(a)); ctx.lineWidth = 1.2; ctx.stroke();
      if (s === 2) { ctx.beginPath(); ctx.moveTo(px - r, py - r); ctx.lineTo(px + r, py + r); ctx.moveTo(px + r, py - r); ctx.lineTo(px - r, py + r); ctx.stroke(); }
      if (self.labels) { ctx.fillStyle = "#000"; ctx.font = "10px sans-serif"; ctx.fillText(String(i), px + r + 2, py - r - 2); }
      const g = on.targets ? R.target(k, i) : null;
      if (g) { const gx = sx(g[0]), gy = sy(g[1]); ctx.beginPath(); ctx.moveTo(gx - 5, gy); ctx.lineTo(gx + 5, gy); ctx.moveTo(gx, gy - 5); ctx.lineTo(gx, gy + 5); ctx.strokeStyle = "#333"; ctx.lineWidth = 1; ctx.stroke(); }
    }
    scaleBar();
    const d = document.body.dataset, box = canvas.getBoundingClientRect();
    d.period = k; d.robots = n;
    if (n) {
      const x0 = sx(R.x(k, 0)), y0 = sy(R.y(k, 0));
      d.robot0 = Math.round(x0 + box.left) + "," + Math.round(y0 + box.top);
      d.robot0World = R.x(k, 0) + "," + R.y(k, 0);
    }
    d.canvas = Math.round(box.left) + "," + Math.round(box.top);
    d.drawMs = (performance.now() - started).toFixed(1);
  };
  self.zoomAt = (e) => { const f = Math.exp(-e.deltaY / 500), cx = e.offsetX - canvas.width / 2 - self.panX, cy = e.offsetY - canvas.height / 2 - self.panY; self.panX -= cx * (f - 1); self.panY -= cy * (f - 1); self.zoom *= f; };
  self.resetView = () => { self.zoom = 1; self.panX = self.panY = 0; };
  return self;
}
