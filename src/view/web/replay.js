// The replay page of a rhomp run (view.html): the data embedded by src/view/replay_page.cpp,
// drawn with three.js (global THREE). World frame: z up, metres.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('rhomp-data').textContent);
  const frames = data.frames;
  const frameCount = frames.t.length;
  document.getElementById('title').textContent = data.scenario + ' — ' + data.mode + (data.plant ? ', ' + data.plant + ' plant' : '');

  // --- 3D scene -------------------------------------------------------------------------------
  const container = document.getElementById('scene');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(0xffffff);
  container.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.up.set(0, 0, 1);
  scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 2.2));
  const sun = new THREE.DirectionalLight(0xffffff, 1.5);
  sun.position.set(2, -1, 4);
  scene.add(sun);
  const grid = new THREE.GridHelper(3, 15, 0xbbbbbb, 0xdddddd);
  grid.rotation.x = Math.PI / 2;  // into the xy plane
  scene.add(grid);

  function geometry(part) {
    let g;
    if (part.kind === 'sphere') g = new THREE.SphereGeometry(part.radius, 20, 14);
    else if (part.kind === 'box') g = new THREE.BoxGeometry(part.size[0], part.size[1], part.size[2]);
    else if (part.kind === 'cylinder') g = new THREE.CylinderGeometry(part.radius, part.radius, part.length, 20);
    else if (part.kind === 'mesh') {  // the triangles collision uses, in the shape frame
      g = new THREE.BufferGeometry();
      g.setAttribute('position', new THREE.Float32BufferAttribute(part.vertices, 3));
      g.setIndex(part.triangles);
      g.computeVertexNormals();
    } else g = new THREE.CapsuleGeometry(part.radius, part.length, 6, 16);
    if (part.kind === 'cylinder' || part.kind === 'capsule') g.rotateX(Math.PI / 2);  // three's y axis to URDF's z
    return g;
  }
  function setPose(object, p, offset) {
    object.position.set(p[offset], p[offset + 1], p[offset + 2]);
    object.quaternion.set(p[offset + 4], p[offset + 5], p[offset + 6], p[offset + 3]);  // stored w, x, y, z
  }
  // A robot: one group per link, the link's collision shapes inside at their origins.
  function buildRobot(material) {
    const root = new THREE.Group();
    const links = data.robot.links.map(function (name) {
      const g = new THREE.Group();
      g.name = name;
      root.add(g);
      return g;
    });
    let parts = 0;
    const meshes = [];
    data.robot.parts.forEach(function (part) {
      const mesh = new THREE.Mesh(geometry(part), material);
      setPose(mesh, part.origin, 0);
      mesh.name = part.name;
      links[part.link].add(mesh);
      if (part.kind === 'mesh') meshes.push(mesh);
      ++parts;
    });
    scene.add(root);
    return { root: root, links: links, parts: parts, meshes: meshes };
  }
  const executed = buildRobot(new THREE.MeshStandardMaterial({ color: 0x2e9b3c, roughness: 0.6 }));
  const prior = frames.prior ? buildRobot(new THREE.MeshBasicMaterial({ color: 0xd62728, wireframe: true })) : null;

  function objectColor(name) {
    if (/table/.test(name)) return 0xb08a5a;
    if (/hand/.test(name)) return 0xe8a07a;
    if (/cup/.test(name)) return 0x2f6fd6;
    if (/obstacle/.test(name)) return 0xf08c1a;
    return 0x9a9a9a;
  }
  const objects = data.objects.map(function (o) {
    const g = new THREE.Group();
    g.name = o.name;
    const translucent = /hand/.test(o.name);
    const material = new THREE.MeshStandardMaterial({ color: objectColor(o.name), roughness: 0.7, transparent: translucent, opacity: translucent ? 0.8 : 1 });
    o.parts.forEach(function (part) {
      const mesh = new THREE.Mesh(geometry(part), material);
      setPose(mesh, part.origin, 0);
      g.add(mesh);
    });
    scene.add(g);
    return g;
  });

  // Camera: orbit around a target by dragging, zoom with the wheel.
  const view = { target: new THREE.Vector3(0.3, 0, 0.8), distance: 2.6, azimuth: -0.6, elevation: 0.45 };
  function placeCamera() {
    const c = Math.cos(view.elevation);
    camera.position.set(view.target.x + view.distance * c * Math.cos(view.azimuth),
                        view.target.y + view.distance * c * Math.sin(view.azimuth),
                        view.target.z + view.distance * Math.sin(view.elevation));
    camera.lookAt(view.target);
  }
  let drag = null;
  renderer.domElement.addEventListener('pointerdown', function (e) { drag = { x: e.clientX, y: e.clientY }; });
  window.addEventListener('pointerup', function () { drag = null; });
  window.addEventListener('pointermove', function (e) {
    if (!drag) return;
    view.azimuth -= (e.clientX - drag.x) * 0.008;
    view.elevation = Math.max(-1.4, Math.min(1.5, view.elevation + (e.clientY - drag.y) * 0.008));
    drag = { x: e.clientX, y: e.clientY };
    render();
  });
  renderer.domElement.addEventListener('wheel', function (e) {
    e.preventDefault();
    view.distance = Math.max(0.3, Math.min(20, view.distance * Math.exp(e.deltaY * 0.001)));
    render();
  }, { passive: false });

  // --- timeline -------------------------------------------------------------------------------
  const timeline = document.getElementById('timeline');
  const palette = ['#1f77b4', '#ff7f0e', '#2ca02c', '#9467bd', '#8c564b', '#e377c2', '#7f7f7f', '#bcbd22', '#17becf', '#aec7e8'];
  const t0 = frames.t[0] || 0, t1 = frames.t[frameCount - 1] || 1;
  const margin = { left: 60, right: 250, top: 8, bottom: 18 };
  function xOf(t, w) { return margin.left + (w - margin.left - margin.right) * (t - t0) / Math.max(1e-9, t1 - t0); }
  function drawTimeline() {
    const w = timeline.width = timeline.clientWidth || 1000, h = timeline.height = timeline.clientHeight || 140;
    const ctx = timeline.getContext('2d');
    ctx.fillStyle = '#fff';
    ctx.fillRect(0, 0, w, h);
    ctx.font = '11px sans-serif';
    const band = 16, plotTop = margin.top, plotBottom = h - margin.bottom - band - 4;
    const yOf = function (v) { return plotBottom - (plotBottom - plotTop) * Math.max(0, Math.min(1, v)); };
    ctx.strokeStyle = '#ccc';
    ctx.strokeRect(margin.left, plotTop, w - margin.left - margin.right, plotBottom - plotTop);
    ctx.fillStyle = '#555';
    ctx.fillText('1', margin.left - 12, plotTop + 9);
    ctx.fillText('0', margin.left - 12, plotBottom);
    const legendRows = Math.max(1, Math.floor((plotBottom - plotTop) / 11));
    function series(values, color, width, label, row) {
      ctx.strokeStyle = color;
      ctx.lineWidth = width;
      ctx.beginPath();
      for (let i = 0; i < frameCount; ++i) {
        const x = xOf(frames.t[i], w), y = yOf(values[i]);
        if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
      }
      ctx.stroke();
      ctx.fillStyle = color;
      ctx.fillText(label, w - margin.right + 8 + 120 * Math.floor(row / legendRows), plotTop + 10 + 11 * (row % legendRows));
    }
    data.timeline.skills.forEach(function (s, k) { series(s.a, palette[k % palette.length], 1.2, s.name, k + 1); });
    series(data.timeline.risk, '#000', 2.2, 'risk \u03c1', 0);
    ctx.fillStyle = '#555';
    ctx.fillText('risk,', 4, plotTop + 20);
    ctx.fillText('skill a', 4, plotTop + 32);
    // The active reaction: a band of colour per reaction, none blank.
    const y = h - margin.bottom - band;
    ctx.fillStyle = '#555';
    ctx.fillText('reaction', 4, y + 12);
    const colors = ['#ffffff', '#d62728', '#9467bd', '#ff7f0e', '#17becf', '#8c564b'];
    for (let i = 0; i < frameCount; ++i) {
      const r = data.timeline.reaction[i];
      if (r === 0) continue;
      const x = xOf(frames.t[i], w), x2 = xOf(frames.t[Math.min(i + 1, frameCount - 1)], w);
      ctx.fillStyle = colors[r % colors.length];
      ctx.fillRect(Math.floor(x), y, Math.ceil(x2 - x) + 1, band);
    }
    ctx.strokeStyle = '#ccc';
    ctx.lineWidth = 1;
    ctx.strokeRect(margin.left, y, w - margin.left - margin.right, band);
    data.timeline.reactions.forEach(function (name, r) {
      if (r === 0) return;
      ctx.fillStyle = colors[r % colors.length];
      ctx.fillText(name, w - margin.right + 8 + 80 * ((r - 1) % 3), y + 12);
    });
    ctx.fillStyle = '#555';
    ctx.fillText(t0.toFixed(1) + ' s', margin.left, h - 4);
    ctx.fillText(t1.toFixed(1) + ' s', w - margin.right - 30, h - 4);
    timelineBackground = ctx.getImageData(0, 0, w, h);
  }
  let timelineBackground = null;
  function drawCursor(i) {
    const ctx = timeline.getContext('2d');
    if (!timelineBackground) drawTimeline();
    ctx.putImageData(timelineBackground, 0, 0);
    const x = xOf(frames.t[i], timeline.width);
    ctx.strokeStyle = '#000';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(x + 0.5, 0);
    ctx.lineTo(x + 0.5, timeline.height - margin.bottom);
    ctx.stroke();
  }
  timeline.addEventListener('pointerdown', function (e) {
    const rect = timeline.getBoundingClientRect();
    const t = t0 + (e.clientX - rect.left - margin.left) / Math.max(1, rect.width - margin.left - margin.right) * (t1 - t0);
    let i = 0;
    while (i + 1 < frameCount && frames.t[i + 1] <= t) ++i;
    setFrame(i);
  });

  // --- animation ------------------------------------------------------------------------------
  const scrubber = document.getElementById('scrubber');
  const playButton = document.getElementById('play');
  const speed = document.getElementById('speed');
  const timeLabel = document.getElementById('time');
  scrubber.max = String(Math.max(0, frameCount - 1));
  let current = 0, playing = false, playTime = t0, lastWall = 0;

  const showPrior = document.getElementById('show-prior');
  if (!prior) {
    document.getElementById('prior-toggle').style.display = 'none';
    document.getElementById('prior-legend').style.display = 'none';
  }
  showPrior.addEventListener('change', function () { setFrame(current); });
  function poseRobot(robot, poses) {
    robot.root.visible = !!poses;
    if (poses) robot.links.forEach(function (g, l) { setPose(g, poses, 7 * l); });
  }
  function setFrame(i) {
    current = Math.max(0, Math.min(frameCount - 1, i | 0));
    poseRobot(executed, frames.executed[current]);
    if (prior) poseRobot(prior, showPrior.checked ? frames.prior[current] : null);
    objects.forEach(function (g, o) { setPose(g, frames.objects[current], 7 * o); });
    scrubber.value = String(current);
    timeLabel.textContent = frames.t[current].toFixed(2) + ' s';
    if (!playing) playTime = frames.t[current];
    drawCursor(current);
    render();
  }
  function render() {
    placeCamera();
    renderer.render(scene, camera);
  }
  function resize() {
    const w = container.clientWidth, h = container.clientHeight;
    renderer.setSize(w, h);
    camera.aspect = w / Math.max(1, h);
    camera.updateProjectionMatrix();
    timelineBackground = null;
    drawTimeline();
    setFrame(current);
  }
  function tick(now) {
    if (!playing) return;
    playTime += Math.max(0, now - lastWall) / 1000 * Number(speed.value);
    lastWall = now;
    if (playTime >= t1) { playTime = t1; setPlaying(false); }
    let i = current;
    while (i + 1 < frameCount && frames.t[i + 1] <= playTime) ++i;
    if (playTime < frames.t[i]) i = 0;
    if (i !== current) { const keep = playTime; setFrame(i); playTime = keep; }
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on;
    playButton.textContent = on ? 'Pause' : 'Play';
    if (on) {
      if (current >= frameCount - 1) { setFrame(0); }
      playTime = frames.t[current];
      lastWall = performance.now();
      requestAnimationFrame(tick);
    }
  }
  playButton.addEventListener('click', function () { setPlaying(!playing); });
  scrubber.addEventListener('input', function () { setPlaying(false); setFrame(Number(scrubber.value)); });
  document.addEventListener('keydown', function (e) {
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    else if (e.key === 'ArrowRight') setFrame(current + 1);
    else if (e.key === 'ArrowLeft') setFrame(current - 1);
  });
  window.addEventListener('resize', resize);

  setFrame(0);
  (function frameScene() {  // aim the camera at the robot and the objects of the first frame
    const box = new THREE.Box3();
    box.expandByObject(executed.root);
    objects.forEach(function (o) { box.expandByObject(o); });
    if (!box.isEmpty()) {
      box.getCenter(view.target);
      view.distance = Math.min(6, Math.max(1.0, 1.15 * box.getSize(new THREE.Vector3()).length()));
    }
  })();
  resize();

  // For tests and the console.
  window.rhompReplay = {
    frameCount: frameCount,
    robotPartCount: executed.parts,
    robotMeshCount: executed.meshes.length,
    setMeshesVisible: function (visible) {  // the robot's mesh parts (tests: the pixels only meshes fill)
      executed.meshes.forEach(function (m) { m.visible = visible; });
      if (prior) prior.meshes.forEach(function (m) { m.visible = visible; });
    },
    priorPartCount: prior ? prior.parts : 0,
    objectCount: objects.length,
    setFrame: setFrame,
    frame: function () { return current; },
    play: function () { setPlaying(true); },
    pause: function () { setPlaying(false); },
    linkWorldPosition: function (name) {
      const g = executed.links.find(function (l) { return l.name === name; });
      if (!g) return null;
      const p = new THREE.Vector3();
      g.getWorldPosition(p);
      return [p.x, p.y, p.z];
    },
    linkNames: data.robot.links.slice(),
    sceneStats: function () {  // distinct colours and non-white pixels of the WebGL canvas
      render();
      const gl = renderer.getContext();
      const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight;
      const px = new Uint8Array(4 * w * h);
      gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
      return pixelStats(px, w, h);
    },
    timelineStats: function () {
      const ctx = timeline.getContext('2d');
      return pixelStats(ctx.getImageData(0, 0, timeline.width, timeline.height).data, timeline.width, timeline.height);
    },
  };
  function pixelStats(px, w, h) {
    const colors = new Set();
    let nonWhite = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (px[i] < 250 || px[i + 1] < 250 || px[i + 2] < 250) ++nonWhite;
      if (colors.size < 5000) colors.add((px[i] << 16) | (px[i + 1] << 8) | px[i + 2]);
    }
    return { width: w, height: h, nonWhite: nonWhite, fraction: nonWhite / Math.max(1, w * h), colors: colors.size };
  }
})();
