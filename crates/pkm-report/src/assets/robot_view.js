// Animated view of the robot along an exercise. Reads the JSON in every
// <script type="application/json" class="pkm-animation"> and draws it on the canvas that follows.
(function () {
  "use strict";
  function colour(m) {
    // margin 0 (at a limit) red, 1 (far from limits) green.
    var k = Math.max(0, Math.min(1, m));
    var r = Math.round(220 * (1 - k) + 40 * k);
    var g = Math.round(50 * (1 - k) + 170 * k);
    return "rgb(" + r + "," + g + ",60)";
  }
  function setup(node) {
    var data = JSON.parse(node.textContent);
    var box = node.nextElementSibling;
    var canvas = box.querySelector("canvas");
    var slider = box.querySelector("input[type=range]");
    var button = box.querySelector("button");
    var label = box.querySelector(".pkm-time");
    var ctx = canvas.getContext("2d");
    var frames = data.frames;
    // Oblique projection: x right, z up, y into the page.
    function project(p) {
      return [p[0] + 0.45 * p[1], p[2] + 0.25 * p[1]];
    }
    var pts = [];
    data.base.forEach(function (a) { pts.push(project(a)); });
    frames.forEach(function (f) { f.p.forEach(function (p) { pts.push(project(p)); }); });
    var xs = pts.map(function (p) { return p[0]; });
    var ys = pts.map(function (p) { return p[1]; });
    var x0 = Math.min.apply(null, xs), x1 = Math.max.apply(null, xs);
    var y0 = Math.min.apply(null, ys), y1 = Math.max.apply(null, ys);
    var pad = 30, timeline = 40;
    var scale = Math.min((canvas.width - 2 * pad) / Math.max(x1 - x0, 1e-6),
                         (canvas.height - 2 * pad - timeline) / Math.max(y1 - y0, 1e-6));
    function screen(p) {
      var q = project(p);
      return [pad + (q[0] - x0) * scale, canvas.height - timeline - pad - (q[1] - y0) * scale];
    }
    var tEnd = frames.length ? frames[frames.length - 1].t : 1;
    function draw(k) {
      var f = frames[k];
      ctx.clearRect(0, 0, canvas.width, canvas.height);
      ctx.fillStyle = f.near ? "#fde2e2" : "#ffffff";
      ctx.fillRect(0, 0, canvas.width, canvas.height - timeline);
      // Base triangle and the strut's hinge.
      ctx.strokeStyle = "#555"; ctx.lineWidth = 1.5; ctx.beginPath();
      [0, 1, 2, 0].forEach(function (i, j) {
        var s = screen(data.base[i]);
        if (j === 0) { ctx.moveTo(s[0], s[1]); } else { ctx.lineTo(s[0], s[1]); }
      });
      ctx.stroke();
      // Limbs coloured by margin.
      for (var i = 0; i < 4; i++) {
        var a = screen(data.base[i]), p = screen(f.p[i]);
        ctx.strokeStyle = colour(f.margin[i]); ctx.lineWidth = i === 3 ? 6 : 4;
        ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(p[0], p[1]); ctx.stroke();
        ctx.fillStyle = "#222"; ctx.fillText(String(i + 1), (a[0] + p[0]) / 2 + 5, (a[1] + p[1]) / 2);
      }
      // Platform triangle.
      ctx.strokeStyle = "#1f4e9c"; ctx.fillStyle = "rgba(31,78,156,0.25)"; ctx.lineWidth = 2;
      ctx.beginPath();
      [0, 1, 2].forEach(function (i, j) {
        var s = screen(f.p[i]);
        if (j === 0) { ctx.moveTo(s[0], s[1]); } else { ctx.lineTo(s[0], s[1]); }
      });
      ctx.closePath(); ctx.fill(); ctx.stroke();
      // Timeline with the near-singular stretches.
      var ty = canvas.height - timeline + 12, tw = canvas.width - 2 * pad;
      ctx.fillStyle = "#ddd"; ctx.fillRect(pad, ty, tw, 10);
      ctx.fillStyle = "#d62728";
      data.near.forEach(function (s) {
        ctx.fillRect(pad + tw * s[0] / tEnd, ty, Math.max(2, tw * (s[1] - s[0]) / tEnd), 10);
      });
      ctx.fillStyle = "#000"; ctx.fillRect(pad + tw * f.t / tEnd - 1, ty - 4, 3, 18);
      label.textContent = "t = " + f.t.toFixed(2) + " s" + (f.near ? "  near singular" : "");
    }
    var k = 0, playing = false, timer = null;
    function step() {
      k = (k + 1) % frames.length; slider.value = k; draw(k);
    }
    button.addEventListener("click", function () {
      playing = !playing;
      button.textContent = playing ? "pause" : "play";
      if (playing) { timer = setInterval(step, 40); } else { clearInterval(timer); }
    });
    slider.max = Math.max(0, frames.length - 1);
    slider.addEventListener("input", function () { k = Number(slider.value); draw(k); });
    if (frames.length) { draw(0); }
  }
  var nodes = document.querySelectorAll("script.pkm-animation");
  for (var i = 0; i < nodes.length; i++) { setup(nodes[i]); }
  document.body.setAttribute("data-ready", String(nodes.length));
  // Whether the page fits its window without horizontal scrolling (the report test reads it).
  var root = document.documentElement;
  document.body.setAttribute("data-fits", String(root.scrollWidth <= root.clientWidth));
})();
