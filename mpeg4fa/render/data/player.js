// mpeg4fa browser player: the 2-D face of mpeg4fa/render drawn on a <canvas>, driven by the speech's clock.
// A port of render/deform.py, contours.py and draw.py (and interop/expand.py for FAP 1 / FAP 2); every
// number of the model comes from the page's JSON, exported by render/html.py from the Python model.
// spec_notes.md, "The browser player". Plain ES2017, no libraries, no network.
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("data").textContent);
  const M = DATA.model;
  const T = DATA.table;
  const SIZE = DATA.size;
  const root = document.documentElement;
  const errors = [];
  window.addEventListener("error", (e) => {
    errors.push(String(e.message));
    root.dataset.errors = errors.join(" | ");
  });

  // ---- the model (model.py) ----
  const N = M.ids.length;
  const IX = {};
  M.ids.forEach((id, k) => { IX[id] = k; });
  const NEUTRAL = Float64Array.from(M.neutral);

  // ---- the table (table/fap_table.py layout: 4 viseme, 6 expression fields, then FAPs 3..68) ----
  function b64(text) {
    const bin = atob(text);
    const out = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) out[i] = bin.charCodeAt(i);
    return out;
  }
  const VALUES = new Int32Array(b64(T.values).buffer);
  const MASK = b64(T.mask);
  const FPS = T.fps[0] / T.fps[1];
  function present(frame, fap) {
    const bit = fap - 1;
    return (MASK[frame * T.maskBytes + (bit >> 3)] >> (bit & 7)) & 1;
  }
  function column(fap) { return fap + 7; }

  // interop/expand.py: num / 63 rounded half away from zero
  function round63(num) {
    const magnitude = Math.floor((Math.abs(num) * 2 + 63) / 126);
    return num < 0 ? -magnitude : magnitude;
  }
  // render/deform.py low_level_faps: FAP 1 then FAP 2 written out, each added and clamped
  function lowLevel(frame) {
    const base = frame * T.fields;
    const val = new Array(T.fields);
    const has = new Array(M.numFaps + 1).fill(false);
    for (let c = 0; c < T.fields; c++) val[c] = VALUES[base + c];
    for (let n = 1; n <= M.numFaps; n++) has[n] = present(frame, n) === 1;
    function apply(high, table, add) {
      if (!has[high]) return;
      table.faps.forEach((n, j) => {
        const old = has[n] ? val[column(n)] : 0;
        const [lo, hi] = M.ranges[n - 1];
        val[column(n)] = Math.min(hi, Math.max(lo, old + add(j)));
        has[n] = true;
      });
    }
    const V = M.visemes.poses, E = M.expressions.poses;
    apply(1, M.visemes, (j) => round63(V[val[0]][j] * val[2] + V[val[1]][j] * (63 - val[2])));
    apply(2, M.expressions, (j) => round63(E[val[4]][j] * val[5] + E[val[6]][j] * val[7]));
    const v = new Float64Array(M.numFaps + 1);
    for (let n = 3; n <= M.numFaps; n++) v[n] = has[n] ? val[column(n)] : 0;
    return v;
  }

  // ---- deform.py ----
  const clamp = (x, lo, hi) => Math.min(hi, Math.max(lo, x));
  function rotation(pitch, yaw, roll) {
    const cp = Math.cos(pitch), sp = Math.sin(pitch), cy = Math.cos(yaw), sy = Math.sin(yaw);
    const cr = Math.cos(roll), sr = Math.sin(roll);
    const mul = (a, b) => a.map((row) => [0, 1, 2].map((j) => row[0] * b[0][j] + row[1] * b[1][j] + row[2] * b[2][j]));
    const rRoll = [[cr, -sr, 0], [sr, cr, 0], [0, 0, 1]];
    const rPitch = [[1, 0, 0], [0, cp, -sp], [0, sp, cp]];
    const rYaw = [[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]];
    return mul(mul(rYaw, rPitch), rRoll);
  }

  function contacts(p, tucked) {
    const X = (id) => 3 * IX[id], Y = (id) => 3 * IX[id] + 1;
    const meet = (u, l) => {
      if (p[Y(u)] < p[Y(l)]) p[Y(u)] = p[Y(l)] = (p[Y(u)] + p[Y(l)]) / 2;
    };
    const teeth = p[Y("9.10")];
    for (const [upper, lower] of M.innerPairs) {
      if (tucked && p[Y(upper)] > teeth) p[Y(lower)] = Math.min(p[Y(lower)], teeth);
      else meet(upper, lower);
    }
    for (const [outer, inner] of M.outerUpper) p[Y(outer)] = Math.max(p[Y(outer)], p[Y(inner)] + M.minLip);
    for (const [outer, inner] of M.outerLower) p[Y(outer)] = Math.min(p[Y(outer)], p[Y(inner)] - M.minLip);
    for (const bow of ["8.9", "8.10"]) p[Y(bow)] = Math.max(p[Y(bow)], p[Y("2.2")] + M.minLip);
    for (const [side, inner, outer] of [[1, "2.4", "8.3"], [-1, "2.5", "8.4"]]) {
      p[X(outer)] = side * Math.max(side * p[X(outer)], M.minCorner + 1);
      p[X(inner)] = side * Math.min(Math.max(side * p[X(inner)], M.minCorner), side * p[X(outer)] - 1);
    }
    for (const [corner, between] of [["2.4", ["2.6", "2.8"]], ["2.5", ["2.7", "2.9"]],
      ["8.3", ["8.5", "8.7"]], ["8.4", ["8.6", "8.8"]]]) {
      const reach = p[X(corner)];
      const lo = Math.min(0.2 * reach, 0.8 * reach), hi = Math.max(0.2 * reach, 0.8 * reach);
      for (const point of between) p[X(point)] = clamp(p[X(point)], lo, hi);
    }
    for (const [upper, lower, crease, fold] of M.lids) {
      meet(upper, lower);
      p[Y(crease)] = Math.max(p[Y(crease)], p[Y(upper)] + 1.5);
      p[Y(fold)] = Math.min(p[Y(fold)], p[Y(lower)] - 1.5);
    }
  }

  function deform(faps) {
    const v = Float64Array.from(faps);
    for (const [inner, outer, both] of M.lipPartners) {
      if (v[outer] === 0) v[outer] = v[inner];
      else if (both && v[inner] === 0) v[inner] = v[outer];
    }
    v[3] = Math.max(v[3], 0);
    const local = Float64Array.from(NEUTRAL);
    for (const [p, c, f, w] of M.linear) local[3 * p + c] += w * v[f];
    const lift = M.tongueRollReach * Math.sin(clamp(v[47] * 1e-5, -1.5, 1.5));
    for (const border of ["6.3", "6.4"]) local[3 * IX[border] + 1] += lift;
    contacts(local, v[16] < Math.min(v[17], 0));

    const irisRadius = M.irisd0 * M.irisShare;
    const irises = [], pupils = [];
    for (const [centre, yaw, pitch, dilate] of [["3.5", 23, 25, 29], ["3.6", 24, 26, 30]]) {
      const aYaw = clamp(v[yaw] * 1e-5, -M.maxEyeAngle, M.maxEyeAngle);
      const aPitch = clamp(v[pitch] * 1e-5, -M.maxEyeAngle, M.maxEyeAngle);
      const k = 3 * IX[centre];
      irises.push([local[k] + M.eyeballRadius * Math.sin(aYaw), local[k + 1] - M.eyeballRadius * Math.sin(aPitch),
        local[k + 2]]);
      const diameter = M.irisd0 * M.pupilShare + v[dilate] * M.irisd0 / 1024;
      pupils.push(Math.min(Math.max(diameter / 2, 0.1 * irisRadius), 0.9 * irisRadius));
    }
    const angles = [48, 49, 50].map((n) => clamp(v[n] * 1e-5, -M.maxHeadAngle, M.maxHeadAngle));
    const rot = rotation(angles[0], angles[1], angles[2]);
    const k0 = 3 * IX["7.1"];
    const pivot = [NEUTRAL[k0], NEUTRAL[k0 + 1], NEUTRAL[k0 + 2]];
    const turn = (q) => {
      const d = [q[0] - pivot[0], q[1] - pivot[1], q[2] - pivot[2]];
      return [0, 1, 2].map((i) => rot[i][0] * d[0] + rot[i][1] * d[1] + rot[i][2] * d[2] + pivot[i]);
    };
    const points = Float64Array.from(local);
    for (let p = 0; p < N; p++) {
      if (!M.head[p]) continue;
      const q = turn([local[3 * p], local[3 * p + 1], local[3 * p + 2]]);
      points[3 * p] = q[0]; points[3 * p + 1] = q[1]; points[3 * p + 2] = q[2];
    }
    return {
      local, points, irises, irisRadius, pupils,
      xy: (id) => [points[3 * IX[id]], points[3 * IX[id] + 1]],
      at: (id) => [local[3 * IX[id]], local[3 * IX[id] + 1], local[3 * IX[id] + 2]],
      project: (qs) => qs.map((q) => turn(q).slice(0, 2)),
    };
  }

  // ---- contours.py ----
  const S = M.samples;
  const BASIS = [];
  for (let i = 0; i < S; i++) {
    const t = i / S;
    BASIS.push([0.5 * (-(t ** 3) + 2 * t ** 2 - t), 0.5 * (3 * t ** 3 - 5 * t ** 2 + 2),
      0.5 * (-3 * t ** 3 + 4 * t ** 2 + t), 0.5 * (t ** 3 - t ** 2)]);
  }
  function spline(p, closed) {
    if (p.length < 2) return p.slice();
    let ext, spans;
    if (closed) {
      ext = [p[p.length - 1], ...p, p[0], p[1]];
      spans = p.length;
    } else {
      const a = p[0], b = p[1], y = p[p.length - 1], z = p[p.length - 2];
      ext = [[2 * a[0] - b[0], 2 * a[1] - b[1]], ...p, [2 * y[0] - z[0], 2 * y[1] - z[1]]];
      spans = p.length - 1;
    }
    const out = [];
    for (let s = 0; s < spans; s++) {
      for (const w of BASIS) {
        out.push([0, 1].map((c) => w[0] * ext[s][c] + w[1] * ext[s + 1][c] + w[2] * ext[s + 2][c] + w[3] * ext[s + 3][c]));
      }
    }
    if (!closed) out.push(p[p.length - 1]);
    return out;
  }
  const join = (first, second) => first.concat(second.slice(1, -1));
  const add = (a, b) => [a[0] + b[0], a[1] + b[1]];
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1]];
  const scale = (a, k) => [a[0] * k, a[1] * k];
  const mean = (ps) => scale(ps.reduce(add, [0, 0]), 1 / ps.length);

  function brow(centre) {
    // a tapered eyebrow around its centre line (contours.py _brow); np.gradient's differences
    const n = centre.length;
    const left = [], right = [];
    for (let i = 0; i < n; i++) {
      const s = i / (n - 1);
      const width = 4.2 * (1 - s) + 1.4 * s + 1.0 * Math.sin(Math.PI * s);
      const tan = i === 0 ? sub(centre[1], centre[0]) : i === n - 1 ? sub(centre[n - 1], centre[n - 2])
        : scale(sub(centre[i + 1], centre[i - 1]), 0.5);
      let normal = [-tan[1], tan[0]];
      normal = scale(normal, 1 / Math.max(Math.hypot(normal[0], normal[1]), 1e-9));
      const half = scale(normal, width / 2);
      left.push(add(centre[i], half));
      right.push(sub(centre[i], half));
    }
    return left.concat(right.reverse());
  }

  function teeth(pose, edge, rootId, lower) {
    const e = pose.at(edge), r = pose.at(rootId);
    const half = M.teethReach * Math.abs(NEUTRAL[3 * IX["2.4"]]);
    const arch = lower ? 1 : -1;
    const rim = [];
    for (let i = 0; i < 9; i++) {
      const x = -half + (2 * half * i) / 8;
      rim.push([e[0] + x, e[1] + arch * 2.2 * (x / half) ** 2, e[2]]);
    }
    const outline = pose.project(rim.concat([[e[0] + half, r[1], r[2]], [e[0] - half, r[1], r[2]]]));
    const gaps = [-0.75, -0.42, 0, 0.42, 0.75].map((k) => {
      const x = k * half;
      return pose.project([[e[0] + x, e[1] + arch * 2.2 * (x / half) ** 2, e[2]], [e[0] + x, r[1], r[2]]]);
    });
    return [outline, gaps];
  }

  function faceContours(pose) {
    const p = (...ids) => ids.map(pose.xy);
    const lerp = (a, b, t) => add(pose.xy(a), scale(sub(pose.xy(b), pose.xy(a)), t));
    const c = {};
    c.outline = spline(p("2.1", "2.11", "m.jaw_l", "2.13", "m.cheek_l", "10.7", "10.9", "m.temple_l", "m.crown_l",
      "11.4", "m.crown_r", "m.temple_r", "10.10", "10.8", "m.cheek_r", "2.14", "m.jaw_r", "2.12"), true);
    const hairOuter = spline(p("m.hair_side_l", "m.hair_temple_l", "m.hair_crown_l", "11.5", "m.hair_crown_r",
      "m.hair_temple_r", "m.hair_side_r"));
    c.hair = join(hairOuter, spline(p("m.hair_side_r", "m.hairline_r", "11.2", "11.1", "11.3", "m.hairline_l",
      "m.hair_side_l")));
    const middle = mean(p("11.1", "11.5"));
    c.hairShine = hairOuter.slice(3 * S + 2, 4 * S + 6).map((q) => add(middle, scale(sub(q, middle), 0.84)));
    c.ears = []; c.folds = [];
    for (const [crest, back, lobe, low, high] of [["10.1", "10.3", "10.5", "10.7", "10.9"],
      ["10.2", "10.4", "10.6", "10.8", "10.10"]]) {
      c.ears.push(spline(p(high, crest, back, lobe, low), true));
      const centre = mean(p(high, low));
      c.folds.push(spline(p(crest, back, lobe).map((q) => add(centre, scale(sub(q, centre), 0.6)))));
    }
    const neckline = spline(p("m.neck_l", "m.collar", "m.neck_r"));
    c.neck = [pose.xy("m.neck_top_l"), ...neckline, pose.xy("m.neck_top_r")];
    c.shirt = spline(p("m.neck_l", "m.shoulder_l", "m.arm_l", "m.base_l"))
      .concat(spline(p("m.base_r", "m.arm_r", "m.shoulder_r", "m.neck_r")), neckline.slice().reverse().slice(1, -1));
    c.brows = [brow(spline(p("4.1", "4.3", "4.5"))), brow(spline(p("4.2", "4.4", "4.6")))];
    c.eyes = []; c.upperLids = []; c.lowerLids = []; c.creases = [];
    for (const [inner, upper, outer, lower, crease] of [["3.11", "3.1", "3.7", "3.3", "3.13"],
      ["3.8", "3.2", "3.12", "3.4", "3.14"]]) {
      const top = spline(p(inner, upper, outer));
      const bottom = spline(p(outer, lower, inner));
      c.eyes.push(join(top, bottom));
      c.upperLids.push(top);
      c.lowerLids.push(bottom);
      c.creases.push(spline([lerp(inner, crease, 0.3), pose.xy(crease), lerp(outer, crease, 0.25)]));
    }
    c.irises = pose.project(pose.irises);
    c.irisRadius = pose.irisRadius;
    c.pupils = pose.pupils;
    c.nose = [
      spline([lerp("9.13", "9.1", 0.55), ...p("9.1", "9.5")]),
      spline([lerp("9.14", "9.2", 0.55), ...p("9.2", "9.4")]),
      spline(p("9.5", "9.15", "9.4")),
      spline([...p("9.6", "9.14"), lerp("9.14", "9.2", 0.45)]),
    ];
    const mix = (a, b, d) => add(add(scale(pose.xy(a), 0.5), scale(pose.xy(b), 0.2)), scale(pose.xy(d), 0.3));
    c.nostrils = [mix("9.5", "9.1", "9.3"), mix("9.4", "9.2", "9.3")];
    const outerUpper = spline(p("8.3", "8.5", "8.10", "8.1", "8.9", "8.6", "8.4"));
    const outerLower = spline(p("8.4", "8.8", "8.2", "8.7", "8.3"));
    c.innerUpper = spline(p("2.4", "2.6", "2.2", "2.7", "2.5"));
    c.innerLower = spline(p("2.5", "2.9", "2.3", "2.8", "2.4"));
    c.lips = join(outerUpper, outerLower);
    c.upperLip = outerUpper.concat(c.innerUpper.slice().reverse());
    c.innerMouth = join(c.innerUpper, c.innerLower);
    const [upperTeeth, upperGaps] = teeth(pose, "9.10", "9.8", false);
    const [lowerTeeth, lowerGaps] = teeth(pose, "9.11", "9.9", true);
    c.upperTeeth = upperTeeth; c.lowerTeeth = lowerTeeth; c.upperGaps = upperGaps; c.lowerGaps = lowerGaps;
    const tongue = ["6.3", "6.1", "6.4", "6.4", "6.3"].map(pose.at);
    for (const q of tongue.slice(3)) { q[1] -= 16.0; q[0] *= 1.25; }
    c.tongue = spline(pose.project(tongue), true);
    c.cheeks = p("5.1", "5.2");
    c.tongueOut = pose.at("6.1")[2] > pose.at("9.11")[2];
    return c;
  }

  // ---- draw.py ----
  // Pillow draws on a canvas `factor` times larger with pixel centres at integer coordinates, then reduces;
  // a supersampled coordinate X is X + 0.5 supersampled pixels, (X + 0.5) / factor output pixels, here.
  const FACTOR = Math.max(2, Math.min(4, Math.floor(2048 / Math.max(SIZE, 1))));
  const VIEW = M.view;
  const PX = SIZE / VIEW.span;
  const X0 = VIEW.cx - VIEW.span / 2, Y1 = VIEW.cy + VIEW.span / 2;
  const HALF = 0.5 / FACTOR;
  const rgb = (c) => `rgb(${c[0]},${c[1]},${c[2]})`;
  const ST = {};
  for (const k of Object.keys(M.style)) ST[k] = rgb(M.style[k]);
  const toPx = (q) => [(q[0] - X0) * PX + HALF, (Y1 - q[1]) * PX + HALF];
  const width = (mm) => Math.max(1, Math.round(mm * PX * FACTOR)) / FACTOR;

  function path(ctx, mm, close) {
    ctx.beginPath();
    mm.forEach((q, i) => {
      const [x, y] = toPx(q);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    });
    if (close) ctx.closePath();
  }
  function polygon(ctx, mm, fill, outline, lineMm) {
    if (mm.length < 3) return;
    path(ctx, mm, true);
    ctx.fillStyle = fill;
    ctx.fill("evenodd");
    if (outline) line(ctx, mm.concat([mm[0]]), outline, lineMm);
  }
  function line(ctx, mm, colour, lineMm) {
    if (mm.length < 2) return;
    path(ctx, mm, false);
    ctx.strokeStyle = colour;
    ctx.lineWidth = width(lineMm);
    ctx.lineJoin = "round";
    ctx.lineCap = "butt";
    ctx.stroke();
  }
  function disc(ctx, centre, radiusMm, fill) {
    const [x, y] = toPx(centre);
    ctx.beginPath();
    ctx.arc(x, y, radiusMm * PX, 0, 2 * Math.PI);
    ctx.fillStyle = fill;
    ctx.fill();
  }
  function blob(ctx, centre, rxMm, ryMm, fill) {
    const [x, y] = toPx(centre);
    ctx.beginPath();
    ctx.ellipse(x, y, rxMm * PX, ryMm * PX, 0, 0, 2 * Math.PI);
    ctx.fillStyle = fill;
    ctx.fill();
  }
  function softDisc(ctx, centre, radiusMm, colour, strength) {
    // draw.py soft_disc: a disc of opacity round(255 * strength) / 255, Gaussian-blurred (sigma 0.6 r)
    ctx.save();
    ctx.globalAlpha = Math.round(255 * strength) / 255;
    ctx.filter = `blur(${radiusMm * PX * 0.6}px)`;
    disc(ctx, centre, radiusMm, colour);
    ctx.restore();
  }
  function clipped(ctx, mm, paint) {
    if (mm.length < 3) return;
    ctx.save();
    path(ctx, mm, true);
    ctx.clip("evenodd");
    paint();
    ctx.restore();
  }
  function areaPx(mm) {
    let a = 0;
    for (let i = 0; i < mm.length; i++) {
      const p = mm[i], q = mm[(i + 1) % mm.length];
      a += p[0] * q[1] - q[0] * p[1];
    }
    return Math.abs(a) / 2 * (PX * FACTOR) ** 2;
  }

  function drawContours(ctx, c) {
    ctx.fillStyle = ST.background;
    ctx.fillRect(0, 0, SIZE, SIZE);
    polygon(ctx, c.neck, ST.skin_shadow);
    polygon(ctx, c.shirt, ST.shirt, ST.shirt_line, 1.2);
    c.ears.forEach((ear, k) => {
      polygon(ctx, ear, ST.skin, ST.skin_line, 1.1);
      line(ctx, c.folds[k], ST.skin_line, 1.0);
    });
    polygon(ctx, c.outline, ST.skin, ST.skin_line, 1.3);
    polygon(ctx, c.hair, ST.hair);
    line(ctx, c.hairShine, ST.hair_shine, 3.0);
    for (const cheek of c.cheeks) softDisc(ctx, cheek, 10.0, ST.blush, 0.28);
    for (const b of c.brows) polygon(ctx, b, ST.brow);
    c.eyes.forEach((eye, k) => {
      const iris = c.irises[k], r = c.irisRadius;
      clipped(ctx, eye, () => {
        path(ctx, eye, true);
        ctx.fillStyle = ST.eye_white;
        ctx.fill("evenodd");
        disc(ctx, iris, r, ST.iris_rim);
        disc(ctx, iris, r * 0.86, ST.iris);
        disc(ctx, iris, c.pupils[k], ST.pupil);
        disc(ctx, [iris[0] - 0.3 * r, iris[1] + 0.35 * r], r * 0.2, ST.eye_white);
      });
      line(ctx, c.lowerLids[k], ST.skin_line, 0.7);
      line(ctx, c.upperLids[k], ST.lash, 1.4);
      line(ctx, c.creases[k], ST.skin_line, 0.6);
    });
    for (const stroke of c.nose) line(ctx, stroke, ST.skin_line, 1.0);
    for (const n of c.nostrils) blob(ctx, n, 1.6, 0.9, ST.nostril);
    polygon(ctx, c.lips, ST.lower_lip);
    polygon(ctx, c.upperLip, ST.upper_lip);
    if (areaPx(c.innerMouth) > 1.0) {
      clipped(ctx, c.innerMouth, () => {
        const fill = (mm, colour) => { path(ctx, mm, true); ctx.fillStyle = colour; ctx.fill("evenodd"); };
        fill(c.innerMouth, ST.mouth);
        if (!c.tongueOut) fill(c.tongue, ST.tongue);
        fill(c.lowerTeeth, ST.teeth);
        for (const g of c.lowerGaps) line(ctx, g, ST.tooth_gap, 0.35);
        if (c.tongueOut) fill(c.tongue, ST.tongue);
        fill(c.upperTeeth, ST.teeth);
        for (const g of c.upperGaps) line(ctx, g, ST.tooth_gap, 0.35);
      });
    }
    line(ctx, c.innerUpper, ST.lip_line, 0.8);
    line(ctx, c.innerLower, ST.lip_line, 0.8);
  }

  // ---- the player ----
  const canvas = document.getElementById("face");
  const ctx = canvas.getContext("2d");
  const audio = document.getElementById("audio");
  const playButton = document.getElementById("play");
  const seek = document.getElementById("seek");
  const speed = document.getElementById("speed");
  const clock = document.getElementById("clock");
  const tableSeconds = T.frames / FPS;
  let duration = tableSeconds;
  seek.max = String(Math.max(T.frames - 1, 0));

  // without audio, a clock drives the face: time = start time + elapsed wall time x speed
  const timer = { playing: false, origin: 0, at: 0 };
  function now() {
    if (audio) return audio.currentTime;
    if (!timer.playing) return timer.at;
    return timer.at + (performance.now() - timer.origin) / 1000 * Number(speed.value);
  }
  function setTime(t) {
    t = clamp(t, 0, duration);
    if (audio) {
      try { audio.currentTime = t; } catch (e) { /* not seekable before its metadata: applied on load */ }
      pending = t;
    }
    timer.at = t;
    timer.origin = performance.now();
    show(t);
  }
  let pending = null;
  function playing() { return audio ? !audio.paused : timer.playing; }
  function frameAt(t) { return clamp(Math.floor(t * FPS + 1e-9), 0, T.frames - 1); }

  const words = [], marks = [];
  if (DATA.script) {
    const text = DATA.script.text;
    const host = document.getElementById("text");
    const events = [];
    DATA.script.words.forEach((w, i) => events.push({ at: w[0], kind: "word", order: 1, i, w }));
    DATA.script.bookmarks.forEach((b, i) => events.push({ at: b[0], kind: "mark", order: 0, i, b }));
    // at one offset the bookmarks come first, in script order (a comparator must be consistent)
    events.sort((a, b) => a.at - b.at || a.order - b.order || a.i - b.i);
    let cursor = 0;
    for (const e of events) {
      if (e.at > cursor) host.appendChild(document.createTextNode(text.slice(cursor, e.at)));
      cursor = Math.max(cursor, e.at);
      const span = document.createElement("span");
      if (e.kind === "word") {
        span.className = "word";
        span.textContent = text.slice(e.w[0], e.w[1]);
        cursor = Math.max(cursor, e.w[1]);
        words.push({ span, start: e.w[2] / 1000, end: e.w[3] / 1000 });
        span.addEventListener("click", () => setTime(e.w[2] / 1000));
      } else {
        span.className = "mark";
        span.textContent = e.b[1];
        if (e.b[2] !== null) {
          marks.push({ span, at: e.b[2] / 1000, until: (e.b[2] + e.b[3]) / 1000 });
          span.title = `at ${(e.b[2] / 1000).toFixed(3)} s`;
        } else {
          span.title = "not reported by the speech engine";
        }
      }
      host.appendChild(span);
    }
    host.appendChild(document.createTextNode(text.slice(cursor)));
  }

  let shown = -1;
  function show(t) {
    const frame = frameAt(t);
    if (frame !== shown && T.frames > 0) {
      drawContours(ctx, faceContours(deform(lowLevel(frame))));
      shown = frame;
      root.dataset.frame = String(frame);
    }
    seek.value = String(frame);
    clock.textContent = `${t.toFixed(2)} / ${duration.toFixed(2)} s, frame ${frame}`;
    for (const w of words) w.span.classList.toggle("now", t >= w.start && t < w.end);
    for (const m of marks) {
      // a bookmark is lit while its transition runs (it takes effect at its time), then stays marked
      m.span.classList.toggle("on", t >= m.at && t < Math.max(m.until, m.at + 0.25));
      m.span.classList.toggle("past", t >= Math.max(m.until, m.at + 0.25));
    }
  }

  function tick() {
    const t = now();
    if (!audio && timer.playing && t >= duration) {
      timer.playing = false;
      timer.at = duration;
      playButton.textContent = "Play";
    }
    show(Math.min(t, duration));
    if (playing()) requestAnimationFrame(tick);
  }
  function play() {
    if (audio) {
      audio.playbackRate = Number(speed.value);
      if (audio.ended || audio.currentTime >= duration) audio.currentTime = 0;
      audio.play().catch((e) => { clock.textContent = `cannot play the audio: ${e.message}`; });
    } else {
      if (timer.at >= duration) timer.at = 0;
      timer.playing = true;
      timer.origin = performance.now();
    }
    playButton.textContent = "Pause";
    requestAnimationFrame(tick);
  }
  function pause() {
    if (audio) audio.pause();
    else { timer.at = now(); timer.playing = false; }
    playButton.textContent = "Play";
    show(now());
  }
  playButton.addEventListener("click", () => (playing() ? pause() : play()));
  seek.addEventListener("input", () => setTime((Number(seek.value) + 0.5) / FPS));
  speed.addEventListener("change", () => {
    if (audio) audio.playbackRate = Number(speed.value);
    else { timer.at = now(); timer.origin = performance.now(); }
  });
  if (audio) {
    audio.addEventListener("loadedmetadata", () => {
      if (isFinite(audio.duration)) duration = Math.max(tableSeconds, audio.duration);
      if (pending !== null) { try { audio.currentTime = pending; } catch (e) { /* keep the drawn frame */ } }
      show(now());
    });
    audio.addEventListener("pause", () => { playButton.textContent = "Play"; show(now()); });
    audio.addEventListener("ended", () => { playButton.textContent = "Play"; });
  }

  // #t=1.5 (seconds) or #frame=37: that moment, paused (the tests use it)
  function fromHash() {
    const m = /^#(t|frame)=([0-9.]+)$/.exec(location.hash);
    if (!m) return false;
    if (playing()) pause();
    const value = Number(m[2]);
    setTime(m[1] === "t" ? value : (value + 0.5) / FPS);
    return true;
  }
  window.addEventListener("hashchange", fromHash);
  if (!fromHash()) setTime(0);
  root.dataset.status = "ready";
})();
