// The report's 3-D replay: the project's own canvas drawing, no library and no network (GPL-3.0-or-later).
// It reads the JSON of harness/validation/replay.py from the element #replay-data: frames every `dt` s, per
// track x, y, z (m, world NWU: x north, y west, z up) and the body's x and y axes in the world frame (`ex`,
// `ey`, computed there from the attitude), so that no rotation is worked out here.
(function () {
  "use strict";
  var D = JSON.parse(document.getElementById("replay-data").textContent);
  var cv = document.getElementById("replay-canvas"), g = cv.getContext("2d");
  var slider = document.getElementById("replay-time"), button = document.getElementById("replay-play");
  var speed = document.getElementById("replay-speed"), readout = document.getElementById("replay-clock");
  var az = -2.2, el = 0.5, frame = 0, playing = false, last = null, t = 0;
  slider.max = D.n - 1;

  // The scene's box: every track and the setpoint, so that the camera frames them all.
  var lo = [Infinity, Infinity, 0], hi = [-Infinity, -Infinity, -Infinity];
  function grow(xs, ys, zs) {
    for (var i = 0; i < xs.length; i++) {
      var p = [xs[i], ys[i], zs[i]];
      for (var a = 0; a < 3; a++) { lo[a] = Math.min(lo[a], p[a]); hi[a] = Math.max(hi[a], p[a]); }
    }
  }
  D.tracks.forEach(function (tr) { grow(tr.x, tr.y, tr.z); });
  if (D.setpoint) grow(D.setpoint.x, D.setpoint.y, D.setpoint.z);
  var centre = [0, 1, 2].map(function (a) { return (lo[a] + hi[a]) / 2; });
  var size = Math.max(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2], 0.3);

  // Orthographic camera at azimuth az, elevation el: screen right r = (-sin az, cos az, 0), up u = d x r.
  function project(p) {
    var x = p[0] - centre[0], y = p[1] - centre[1], z = p[2] - centre[2];
    var ca = Math.cos(az), sa = Math.sin(az), ce = Math.cos(el), se = Math.sin(el);
    var right = -sa * x + ca * y;
    var up = -se * ca * x - se * sa * y + ce * z;
    var s = 0.8 * Math.min(cv.width, cv.height) / size;
    return [cv.width / 2 + s * right, cv.height / 2 - s * up];
  }
  function line(points, colour, width) {
    g.strokeStyle = colour; g.lineWidth = width; g.beginPath();
    points.forEach(function (p, i) { var q = project(p); if (i) g.lineTo(q[0], q[1]); else g.moveTo(q[0], q[1]); });
    g.stroke();
  }
  // A point (bx, by) of the body's x-y plane (the arms and the rotors lie in it), in the world frame.
  function pose(tr, k, b) {
    var s = D.vehicle_scale, ex = tr.ex[k], ey = tr.ey[k];
    return [0, 1, 2].map(function (a) { return [tr.x, tr.y, tr.z][a][k] + s * (b[0] * ex[a] + b[1] * ey[a]); });
  }
  function vehicle(tr, k) {
    var h = D.hubs;
    line([pose(tr, k, h[0]), pose(tr, k, h[2])], tr.colour, 2);
    line([pose(tr, k, h[1]), pose(tr, k, h[3])], tr.colour, 2);
    line([pose(tr, k, [0, 0]), pose(tr, k, [0.9 * h[0][0], 0])], tr.colour, 3);  // the nose
    h.forEach(function (c) {
      var ring = [];
      for (var i = 0; i <= 16; i++) {
        var a = i * Math.PI / 8;
        ring.push(pose(tr, k, [c[0] + D.prop_radius * Math.cos(a), c[1] + D.prop_radius * Math.sin(a)]));
      }
      line(ring, tr.colour, 1);
    });
  }
  function draw() {
    g.clearRect(0, 0, cv.width, cv.height);
    var step = Math.pow(10, Math.floor(Math.log10(size)));  // ground grid at z = 0, in round metres
    if (size / step < 4) step /= (size / step < 2 ? 5 : 2);
    for (var gx = Math.floor(lo[0] / step) * step; gx <= hi[0] + step; gx += step)
      line([[gx, Math.floor(lo[1] / step) * step, 0], [gx, Math.ceil(hi[1] / step) * step, 0]], "#ddd", 1);
    for (var gy = Math.floor(lo[1] / step) * step; gy <= hi[1] + step; gy += step)
      line([[Math.floor(lo[0] / step) * step, gy, 0], [Math.ceil(hi[0] / step) * step, gy, 0]], "#ddd", 1);
    var o = [centre[0], centre[1], 0], axes = [["x (N)", [1, 0, 0]], ["y (W)", [0, 1, 0]], ["z", [0, 0, 1]]];
    g.font = "12px sans-serif";
    axes.forEach(function (a) {
      var tip = [o[0] + 0.15 * size * a[1][0], o[1] + 0.15 * size * a[1][1], o[2] + 0.15 * size * a[1][2]];
      line([o, tip], "#888", 1); var q = project(tip); g.fillStyle = "#666"; g.fillText(a[0], q[0] + 3, q[1]);
    });
    D.tracks.forEach(function (tr) {
      var k = Math.min(frame, tr.x.length - 1), trail = [];
      for (var i = 0; i <= k; i++) trail.push([tr.x[i], tr.y[i], tr.z[i]]);
      g.globalAlpha = 0.6; line(trail, tr.colour, 1);
      line([[tr.x[k], tr.y[k], tr.z[k]], [tr.x[k], tr.y[k], 0]], tr.colour, 0.5); g.globalAlpha = 1;  // to the ground
      vehicle(tr, k);
    });
    if (D.setpoint) {
      var sp = project([D.setpoint.x[frame], D.setpoint.y[frame], D.setpoint.z[frame]]);
      g.strokeStyle = D.setpoint.colour; g.lineWidth = 2; g.beginPath(); g.arc(sp[0], sp[1], 6, 0, 2 * Math.PI); g.stroke();
    }
    D.tracks.concat(D.setpoint ? [{ name: "setpoint", colour: D.setpoint.colour }] : []).forEach(function (tr, i) {
      g.fillStyle = tr.colour; g.fillRect(10, 12 + 16 * i, 12, 8); g.fillText(tr.name, 28, 20 + 16 * i);
    });
    readout.textContent = "t = " + (frame * D.dt).toFixed(2) + " s of " + ((D.n - 1) * D.dt).toFixed(2) + " s";
    slider.value = frame;
  }
  function tick(now) {
    if (!playing) return;
    if (last !== null) t += (now - last) / 1000 * Number(speed.value);
    last = now;
    frame = Math.min(D.n - 1, Math.floor(t / D.dt));
    if (frame >= D.n - 1) { playing = false; button.textContent = "play"; }
    draw();
    if (playing) requestAnimationFrame(tick);
  }
  button.addEventListener("click", function () {
    playing = !playing; button.textContent = playing ? "pause" : "play"; last = null;
    if (playing && frame >= D.n - 1) frame = 0;
    t = frame * D.dt;
    if (playing) requestAnimationFrame(tick);
  });
  slider.addEventListener("input", function () { frame = Number(slider.value); t = frame * D.dt; draw(); });
  var drag = null;  // drag the scene to turn the camera
  cv.addEventListener("mousedown", function (e) { drag = [e.clientX, e.clientY, az, el]; });
  window.addEventListener("mouseup", function () { drag = null; });
  window.addEventListener("mousemove", function (e) {
    if (!drag) return;
    az = drag[2] - (e.clientX - drag[0]) / 150;
    el = Math.max(-1.5, Math.min(1.5, drag[3] + (e.clientY - drag[1]) / 150));
    draw();
  });
  frame = Number(new URLSearchParams(location.search).get("replay_frame") || 0) || 0;
  frame = Math.max(0, Math.min(D.n - 1, frame));
  t = frame * D.dt;
  draw();
})();
