/* uvms animation viewer (part of uvms, BSD-3-Clause). Needs the global THREE (three-uvms.min.js).
 *
 * UVMS.view(container, D) draws one run: D is the JSON that uvms.viz.animate.animation_data()
 * writes (arrays as base64 little-endian float32). The world is NED (z down): the camera's up
 * vector is -z, so the sea surface is up on the screen, north/forward (+x) to the right.
 *
 * The page's URL hash controls every view on the page, for deterministic screenshots:
 *   #t=5            seek to t = 5 s and pause
 *   #hide=robot,... hide parts: robot, vehicle (the root body alone), ghost, trail, ref, plane,
 *                   force, grid, overlay, ui
 *   #empty          the same as #hide=robot,ghost
 * window.uvmsReady counts the views that have drawn their first frame.
 */
(function () {
  "use strict";
  const T = THREE;

  function f32(b64) {
    if (b64 === null || b64 === undefined) return null;
    const s = atob(b64);
    const u8 = new Uint8Array(s.length);
    for (let i = 0; i < s.length; i++) u8[i] = s.charCodeAt(i);
    return new Float32Array(u8.buffer);
  }
  function u32(b64) {
    const f = f32(b64);
    return f === null ? null : new Uint32Array(f.buffer);
  }

  function hashOptions() {
    const h = (window.location.hash || "").replace(/^#/, "");
    const o = { t: null, hide: new Set() };
    for (const part of h.split("&")) {
      if (!part) continue;
      const [k, v] = part.split("=");
      if (k === "t" && v !== undefined && isFinite(parseFloat(v))) o.t = parseFloat(v);
      else if (k === "hide" && v) v.split(",").forEach((x) => o.hide.add(x));
      else if (k === "empty") { o.hide.add("robot"); o.hide.add("ghost"); }
    }
    return o;
  }

  function material(color, ghost) {
    if (ghost) {
      return new T.MeshStandardMaterial({ color: new T.Color(0.3, 0.85, 1.0), transparent: true, opacity: 0.3,
        depthWrite: false, roughness: 0.6 });
    }
    const m = new T.MeshStandardMaterial({ color: new T.Color(color[0], color[1], color[2]), roughness: 0.55,
      metalness: 0.1 });
    if (color[3] < 1) { m.transparent = true; m.opacity = color[3]; }
    return m;
  }

  function shapeGeometry(s) {
    let g;
    if (s.kind === "box") g = new T.BoxGeometry(s.size[0], s.size[1], s.size[2]);
    else if (s.kind === "sphere") g = new T.SphereGeometry(s.radius, 24, 16);
    else if (s.kind === "cylinder") {
      g = new T.CylinderGeometry(s.radius, s.radius, s.length, 28);
      g.rotateX(Math.PI / 2); // URDF cylinders lie along z, three.js's along y
    } else if (s.kind === "mesh") {
      g = new T.BufferGeometry();
      g.setAttribute("position", new T.BufferAttribute(f32(s.vertices), 3));
      g.setIndex(new T.BufferAttribute(u32(s.faces), 1));
      g.computeVertexNormals();
    } else throw new Error("uvms: unknown shape kind " + s.kind);
    return g;
  }

  function makeBodies(D, root, ghost, hideVehicle) {
    const groups = D.bodies.map(() => { const g = new T.Group(); g.matrixAutoUpdate = true; root.add(g); return g; });
    for (const s of D.shapes) {
      if ((ghost && !D.ghost.bodies.includes(s.body)) || (hideVehicle && s.body === 0)) continue;
      const mat = material(s.color, ghost);
      if (s.kind === "mesh") mat.side = T.DoubleSide; // meshes' triangle winding is not always consistent
      const mesh = new T.Mesh(shapeGeometry(s), mat);
      mesh.position.set(s.pos[0], s.pos[1], s.pos[2]);
      mesh.quaternion.set(s.quat[0], s.quat[1], s.quat[2], s.quat[3]);
      groups[s.body].add(mesh);
    }
    return groups;
  }

  function polyline(points, n, color, opacity, order) {
    const g = new T.BufferGeometry();
    g.setAttribute("position", new T.BufferAttribute(points, 3));
    g.setDrawRange(0, n);
    // the reference writes no depth, so the trail drawn after it wins where the two coincide
    const m = new T.LineBasicMaterial({ color: color, transparent: opacity < 1, opacity: opacity, depthWrite: order > 0 });
    const line = new T.Line(g, m);
    line.renderOrder = order;
    return line;
  }

  function arrow(color) {
    // unit arrow along +z, scaled per frame: a shaft and a head
    const grp = new T.Group();
    const mat = new T.MeshStandardMaterial({ color: color, roughness: 0.4 });
    const shaft = new T.Mesh(new T.CylinderGeometry(1, 1, 1, 16).rotateX(Math.PI / 2).translate(0, 0, 0.5), mat);
    const head = new T.Mesh(new T.ConeGeometry(1, 1, 20).rotateX(Math.PI / 2).translate(0, 0, 0.5), mat);
    grp.add(shaft); grp.add(head);
    return { grp, shaft, head };
  }

  function View(container, D) {
    const opts = hashOptions();
    const t = f32(D.t);
    const nT = t.length, nB = D.bodies.length;
    const poses = f32(D.poses);
    const ghostPoses = D.ghost ? f32(D.ghost.poses) : null;
    const ee = f32(D.ee), ref = f32(D.ref), force = f32(D.force);
    const overlay = (D.overlay || []).map((o) => ({ label: o.label, unit: o.unit, digits: o.digits, v: f32(o.values) }));

    container.classList.add("uvms-anim");
    const canvasBox = document.createElement("div");
    canvasBox.className = "uvms-canvas";
    container.appendChild(canvasBox);
    const renderer = new T.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    canvasBox.appendChild(renderer.domElement);

    const scene = new T.Scene();
    scene.background = new T.Color(0x0b2a40);
    scene.add(new T.HemisphereLight(0xdfefff, 0x203040, 1.6));
    const sun = new T.DirectionalLight(0xffffff, 2.0);
    sun.position.set(-2, 1, -6); // above (NED: -z) and a little behind
    scene.add(sun);

    const bmin = D.bounds.min, bmax = D.bounds.max;
    const center = new T.Vector3((bmin[0] + bmax[0]) / 2, (bmin[1] + bmax[1]) / 2, (bmin[2] + bmax[2]) / 2);
    const radius = Math.max(0.5, 0.5 * Math.hypot(bmax[0] - bmin[0], bmax[1] - bmin[1], bmax[2] - bmin[2]));
    const camera = new T.PerspectiveCamera(40, 1, radius / 100, radius * 100);
    camera.up.set(0, 0, -1); // NED: up on the screen is -z
    const dir = new T.Vector3(-0.3, 1.0, -0.4).normalize(); // from starboard, a little behind, above
    camera.position.copy(center).addScaledVector(dir, 0.8 * radius / Math.sin((20 * Math.PI) / 180));
    const controls = new T.OrbitControls(camera, renderer.domElement);
    controls.target.copy(center);
    controls.update();

    const hidden = (k) => opts.hide.has(k);
    if (!hidden("grid")) {
      const cell = radius < 1 ? 0.25 : radius < 3 ? 0.5 : 1; // m
      const size = Math.max(2, 2 * Math.ceil(radius));
      const grid = new T.GridHelper(size, Math.round(size / cell), 0x3f6680, 0x1f4259);
      grid.rotation.x = Math.PI / 2; // three's grid lies in x-z; ours in the horizontal x-y plane
      grid.position.set(center.x, center.y, bmax[2] + 0.3); // just below everything (z down)
      scene.add(grid);
    }
    if (D.plane && !hidden("plane")) {
      const s = D.plane.size;
      const pm = new T.Mesh(new T.PlaneGeometry(s, s), new T.MeshStandardMaterial({ color: 0xd9a066, emissive: 0x3a2610, transparent: true,
        opacity: 0.5, side: T.DoubleSide, depthWrite: false }));
      const n = new T.Vector3(D.plane.normal[0], D.plane.normal[1], D.plane.normal[2]).normalize();
      pm.quaternion.setFromUnitVectors(new T.Vector3(0, 0, 1), n);
      pm.position.set(D.plane.point[0], D.plane.point[1], D.plane.point[2]);
      scene.add(pm);
      const edges = new T.LineSegments(new T.EdgesGeometry(pm.geometry), new T.LineBasicMaterial({ color: 0xffc27a }));
      edges.quaternion.copy(pm.quaternion); edges.position.copy(pm.position);
      scene.add(edges);
      const dot = new T.Mesh(new T.SphereGeometry(0.025, 16, 12), new T.MeshBasicMaterial({ color: 0xff5533 }));
      dot.position.copy(pm.position);
      scene.add(dot);
    }
    if (ref && !hidden("ref")) scene.add(polyline(ref, ref.length / 3, 0x8fd860, 1.0, 0));
    let trail = null;
    if (ee && !hidden("trail")) { trail = polyline(ee, 1, 0xff66cc, 1.0, 1); scene.add(trail); }
    let farrow = null;
    if (force && !hidden("force")) { farrow = arrow(0xff3b30); scene.add(farrow.grp); }

    const robot = makeBodies(D, scene, false, hidden("vehicle"));
    let ghost = null;
    if (D.ghost && !hidden("ghost")) ghost = makeBodies(D, scene, true, false);

    // ---- UI
    const ov = document.createElement("div");
    ov.className = "uvms-overlay";
    if (hidden("overlay")) ov.style.display = "none";
    container.appendChild(ov);
    const bar = document.createElement("div");
    bar.className = "uvms-bar";
    if (hidden("ui")) bar.style.display = "none";
    const play = document.createElement("button");
    const speed = document.createElement("select");
    [0.25, 0.5, 1, 2, 4, 8, 16].forEach((s) => { const o = document.createElement("option"); o.value = s;
      o.textContent = s + "\u00d7"; if (s === D.speed) o.selected = true; speed.appendChild(o); });
    const slider = document.createElement("input");
    slider.type = "range"; slider.min = t[0]; slider.max = t[nT - 1]; slider.step = "any"; slider.value = t[0];
    const clock = document.createElement("span");
    bar.append(play, speed, slider, clock);
    container.appendChild(bar);
    const legend = document.createElement("div");
    legend.className = "uvms-legend";
    const items = [];
    if (ref && !hidden("ref")) items.push(["#8fd860", "reference path"]);
    if (trail) items.push(["#ff66cc", "end-effector trail"]);
    if (farrow) items.push(["#ff3b30", `force on the object (${D.forceLength} m = ${D.forceDes} N)`]);
    if (ghost) items.push(["#4dd9ff", "recorded pose (ghost)"]);
    for (const [c, txt] of items) {
      const row = document.createElement("div");
      const sw = document.createElement("span");
      sw.style.cssText = `display:inline-block;width:14px;height:3px;margin:0 6px 3px 0;background:${c}`;
      row.append(sw, txt);
      legend.appendChild(row);
    }
    if (!items.length || hidden("overlay")) legend.style.display = "none";
    container.appendChild(legend);
    if (D.title) { const h = document.createElement("div"); h.className = "uvms-title"; h.textContent = D.title;
      container.appendChild(h); }

    let time = opts.t !== null ? Math.min(Math.max(opts.t, t[0]), t[nT - 1]) : t[0];
    let playing = opts.t === null && D.autoplay;
    let last = null;

    // ---- one frame: interpolate between samples k and k+1
    const qa = new T.Quaternion(), qb = new T.Quaternion();
    function frameAt(tt) {
      let lo = 0, hi = nT - 1;
      if (tt <= t[0]) return [0, 0];
      if (tt >= t[hi]) return [hi, 0];
      while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (t[mid] <= tt) lo = mid; else hi = mid; }
      return [lo, (tt - t[lo]) / (t[lo + 1] - t[lo])];
    }
    function pose(group, P, nb, b, k, a, show) {
      const i = (k * nb + b) * 7;
      group.visible = show && isFinite(P[i]) && isFinite(P[i + 7 * nb * (a > 0 ? 1 : 0)]);
      if (!group.visible) return;
      const j = a > 0 ? i + nb * 7 : i;
      group.position.set(P[i] + a * (P[j] - P[i]), P[i + 1] + a * (P[j + 1] - P[i + 1]), P[i + 2] + a * (P[j + 2] - P[i + 2]));
      qa.set(P[i + 3], P[i + 4], P[i + 5], P[i + 6]);
      if (a > 0) { qb.set(P[j + 3], P[j + 4], P[j + 5], P[j + 6]); qa.slerp(qb, a); }
      group.quaternion.copy(qa);
    }
    const lerp = (A, k, a, d, c) => A[k * d + c] + (a > 0 ? a * (A[(k + 1) * d + c] - A[k * d + c]) : 0);
    function update() {
      const [k, a] = frameAt(time);
      for (let b = 0; b < nB; b++) pose(robot[b], poses, nB, b, k, a, !hidden("robot"));
      if (ghost) {
        const nbg = D.ghost.bodies.length;
        D.ghost.bodies.forEach((b, i) => pose(ghost[b], ghostPoses, nbg, i, k, a, true));
      }
      if (trail) trail.geometry.setDrawRange(0, k + 1);
      if (farrow) {
        const fx = lerp(force, k, a, 3, 0), fy = lerp(force, k, a, 3, 1), fz = lerp(force, k, a, 3, 2);
        const fn = Math.hypot(fx, fy, fz);
        const L = (D.forceLength * fn) / D.forceDes;
        farrow.grp.visible = fn > 1e-3 * D.forceDes && isFinite(L);
        if (farrow.grp.visible) {
          farrow.grp.position.set(lerp(ee, k, a, 3, 0), lerp(ee, k, a, 3, 1), lerp(ee, k, a, 3, 2));
          farrow.grp.quaternion.setFromUnitVectors(new T.Vector3(0, 0, 1), new T.Vector3(fx / fn, fy / fn, fz / fn));
          const head = Math.min(0.3 * L, 0.08), r = 0.012;
          farrow.shaft.scale.set(r, r, Math.max(L - head, 1e-4));
          farrow.head.scale.set(2.5 * r, 2.5 * r, head);
          farrow.head.position.set(0, 0, Math.max(L - head, 0));
        }
      }
      const rows = [`t ${time.toFixed(1)} s`];
      for (const o of overlay) { const x = lerp(o.v, k, a, 1, 0); rows.push(`${o.label} ${Number.isFinite(x) ? x.toFixed(o.digits) : "-"} ${o.unit}`); }
      ov.textContent = rows.join("\n");
      clock.textContent = `${time.toFixed(1)} / ${t[nT - 1].toFixed(1)} s`;
      slider.value = time;
      play.textContent = playing ? "\u275a\u275a pause" : "\u25b6 play";
    }
    function render() { renderer.render(scene, camera); }
    function resize() {
      const w = canvasBox.clientWidth || 800, h = canvasBox.clientHeight || 500;
      renderer.setSize(w, h, false);
      renderer.domElement.style.width = "100%"; renderer.domElement.style.height = "100%";
      camera.aspect = w / h; camera.updateProjectionMatrix();
      render();
    }
    function tick(now) {
      if (playing) {
        if (last !== null) time += ((now - last) / 1000) * parseFloat(speed.value);
        if (time >= t[nT - 1]) { time = t[nT - 1]; playing = false; }
        last = now;
        update(); render();
        requestAnimationFrame(tick);
      } else last = null;
    }
    play.onclick = () => {
      playing = !playing;
      if (playing && time >= t[nT - 1]) time = t[0];
      update(); render();
      if (playing) requestAnimationFrame(tick);
    };
    slider.oninput = () => { time = parseFloat(slider.value); update(); render(); };
    controls.addEventListener("change", render);
    new ResizeObserver(resize).observe(canvasBox);
    resize();
    update(); render();
    window.uvmsReady = (window.uvmsReady || 0) + 1;
    if (playing) requestAnimationFrame(tick);
  }

  window.UVMS = { view: View };
})();
