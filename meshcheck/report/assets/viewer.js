/* meshcheck report viewer: draws one file's model and its defects with three.js
 * (MESHCHECK_THREE, bundled by viewer/build.sh). Reads the page's JSON: #mc-config (colours,
 * camera, which check codes each defect class answers) and #mc-payload-N per file (base64
 * little-endian arrays: float32 positions, uint32 triangle indices, per-triangle shell ids,
 * float32 overlay coordinates). Computes nothing about the mesh: it only draws.
 *
 * Test hooks on <body>: data-meshcheck-viewer = "loading" | "ready" (a complete frame has been
 * drawn) | "error" (no WebGL: a message and the static picture if the page has one), and
 * data-meshcheck-canvas = "x,y,width,height" of the drawing area in CSS pixels and
 * data-meshcheck-camera = "target x,y,z,eye x,y,z" after each frame, and
 * data-meshcheck-ready-ms: milliseconds from navigation to the first frame on screen.
 */
(function () {
  "use strict";

  var body = document.body;
  var config = readJSON("mc-config") || {};
  var THREE = window.MESHCHECK_THREE;
  var viewerEl = document.getElementById("mc-viewer");
  var stage = document.getElementById("mc-stage");
  var canvas = document.getElementById("mc-canvas");
  var messageEl = document.getElementById("mc-message");
  var fallbackEl = document.getElementById("mc-fallback");
  var ORDER = ["boundary", "nonmanifold", "pinch", "flip", "crossing", "thin", "overhang"];

  var renderer = null;
  var headlight = null;
  var scene = null;
  var camera = null;
  var controls = null;
  var lineMaterials = [];
  var overlayObjects = {}; // class name -> three object
  var overlayBoxes = {}; // class name -> {center, radius}
  var model = null; // {center: Vector3, radius: number}
  var current = null; // payload of the file shown
  var firstFrameDone = false;
  var webglFailed = false;

  function readJSON(id) {
    var el = document.getElementById(id);
    if (!el) return null;
    try {
      return JSON.parse(el.textContent);
    } catch (e) {
      return null;
    }
  }

  function decode(b64, Type) {
    var text = atob(b64 || "");
    var bytes = new Uint8Array(text.length);
    for (var i = 0; i < text.length; i++) bytes[i] = text.charCodeAt(i);
    return new Type(bytes.buffer, 0, bytes.length / Type.BYTES_PER_ELEMENT);
  }

  function rgb(c) {
    return new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255);
  }

  function styleOf(name) {
    return (config.styles && config.styles[name]) || { rgb: [0, 0, 0], mark: "", label: name };
  }

  function showMessage(text) {
    if (!messageEl) return;
    messageEl.textContent = text;
    messageEl.hidden = !text;
  }

  var failure = "";
  function fail(reason) {
    webglFailed = true;
    failure = reason;
    body.dataset.meshcheckViewer = "error";
    if (canvas) canvas.hidden = true;
    explainFailure(current);
  }

  function explainFailure(data) {
    showFallback(data);
    showMessage(
      "The 3D view needs WebGL, which this browser does not offer (" + failure + "). " +
        (data && data.png ? "A static picture is shown instead." : "No static picture is included.") +
        " The findings and stats are complete without it."
    );
  }

  function showFallback(data) {
    if (!fallbackEl) return;
    if (data && data.png) {
      fallbackEl.src = data.png;
      fallbackEl.hidden = false;
    } else {
      fallbackEl.removeAttribute("src");
      fallbackEl.hidden = true;
    }
  }

  // ------------------------------------------------------------------ renderer

  function createRenderer() {
    if (!THREE) throw new Error("three.js did not load");
    var probe = document.createElement("canvas");
    if (!(probe.getContext("webgl2") || probe.getContext("webgl"))) {
      throw new Error("no WebGL context");
    }
    THREE.ColorManagement.enabled = false; // colours pass through exactly as the palette says
    renderer = new THREE.WebGLRenderer({
      canvas: canvas,
      antialias: true,
      preserveDrawingBuffer: true, // screenshots read the last frame
    });
    renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    // drawn in the order added (the model, then the overlays in ORDER); no depth sorting,
    // which would also ask every geometry for a bounding sphere (NaN with a NaN coordinate)
    renderer.sortObjects = false;
    renderer.setPixelRatio(window.devicePixelRatio || 1);
    renderer.setClearColor(rgb(config.background || [250, 250, 250]), 1);
    scene = new THREE.Scene();
    camera = new THREE.PerspectiveCamera(cam().fov, 1, 0.01, 100);
    camera.up.fromArray(cam().up);
    scene.add(camera);
    var sky = new THREE.HemisphereLight(0xffffff, 0x8a8a8a, 2.0);
    sky.position.set(0, 0, 1); // z is up
    scene.add(sky);
    // a headlight from a little above and left of the eye: the side you look at is lit
    headlight = new THREE.DirectionalLight(0xffffff, 1.8);
    scene.add(headlight);
    scene.add(headlight.target);
    controls = new THREE.OrbitControls(camera, canvas);
    controls.screenSpacePanning = true;
    controls.enableDamping = false;
    controls.addEventListener("change", function () {
      updateClip();
      draw();
    });
  }

  function cam() {
    return config.camera || { direction: [1, -1.6, 1.2], up: [0, 0, 1], fov: 35, margin: 1.08 };
  }

  function size() {
    var w = Math.max(1, stage.clientWidth);
    var h = Math.max(1, stage.clientHeight);
    return { w: w, h: h };
  }

  function resize() {
    if (!renderer) return;
    var s = size();
    renderer.setSize(s.w, s.h, false);
    camera.aspect = s.w / s.h;
    camera.updateProjectionMatrix();
    var ratio = renderer.getPixelRatio();
    lineMaterials.forEach(function (m) {
      m.resolution.set(s.w * ratio, s.h * ratio);
    });
    pixelRatioUniforms(ratio);
    publishCanvas();
    draw();
  }

  function publishCanvas() {
    var r = stage.getBoundingClientRect();
    body.dataset.meshcheckCanvas = [
      Math.round(r.left + window.scrollX),
      Math.round(r.top + window.scrollY),
      Math.round(r.width),
      Math.round(r.height),
    ].join(",");
  }

  function publishCamera() {
    var t = controls.target, p = camera.position;
    body.dataset.meshcheckCamera = [t.x, t.y, t.z, p.x, p.y, p.z]
      .map(function (v) {
        return v.toPrecision(6);
      })
      .join(",");
  }

  // drawn at once on every change (as three's examples do with OrbitControls): a frame
  // requested for later may never come in a page that is not being shown
  function draw() {
    if (!renderer) return;
    aimHeadlight();
    renderer.render(scene, camera);
    publishCamera();
    if (!firstFrameDone) {
      firstFrameDone = true;
      // the frame just drawn is on screen once the browser has painted it
      requestAnimationFrame(function () {
        body.dataset.meshcheckViewer = "ready";
        if (window.performance) body.dataset.meshcheckReadyMs = Math.round(performance.now());
      });
    }
  }

  // ------------------------------------------------------------------ camera

  function aimHeadlight() {
    camera.updateMatrixWorld();
    headlight.position.copy(camera.localToWorld(new THREE.Vector3(-0.5, 0.45, 0)));
    headlight.target.position.copy(camera.localToWorld(new THREE.Vector3(0, 0, -1)));
    headlight.target.updateMatrixWorld();
  }

  function frame(center, radius, keepDirection) {
    var c = cam();
    var dir;
    if (keepDirection) {
      dir = camera.position.clone().sub(controls.target);
      if (dir.lengthSq() === 0) dir.fromArray(c.direction);
    } else {
      dir = new THREE.Vector3().fromArray(c.direction);
    }
    dir.normalize();
    var r = radius > 0 ? radius : 1;
    var vfov = (c.fov * Math.PI) / 180;
    var hfov = 2 * Math.atan(Math.tan(vfov / 2) * camera.aspect);
    var distance = (r * c.margin) / Math.sin(Math.min(vfov, hfov) / 2);
    controls.target.copy(center);
    camera.position.copy(center).addScaledVector(dir, distance);
    camera.lookAt(center);
    updateClip();
    controls.update();
    draw();
  }

  function updateClip() {
    if (!model) return;
    var d = camera.position.distanceTo(controls.target);
    var reach = controls.target.distanceTo(model.center) + model.radius;
    camera.near = Math.max(d - reach * 1.5, d * 0.002, model.radius * 1e-6);
    camera.far = d + reach * 1.5 + model.radius;
    camera.updateProjectionMatrix();
  }

  function resetView() {
    if (model) frame(model.center, model.radius, false);
  }

  function orbit(azimuth, elevation) {
    var target = controls.target;
    var offset = camera.position.clone().sub(target);
    var up = camera.up.clone().normalize();
    offset.applyAxisAngle(up, azimuth);
    var right = new THREE.Vector3().crossVectors(offset, up);
    if (right.lengthSq() > 0) {
      var turned = offset.clone().applyAxisAngle(right.normalize(), elevation);
      // stop short of the poles (OrbitControls does the same)
      if (Math.abs(turned.clone().normalize().dot(up)) < 0.995) offset = turned;
    }
    camera.position.copy(target).add(offset);
    camera.lookAt(target);
    controls.update();
  }

  function zoom(factor) {
    var offset = camera.position.clone().sub(controls.target).multiplyScalar(factor);
    camera.position.copy(controls.target).add(offset);
    controls.update();
  }

  function onKey(event) {
    var step = Math.PI / 24;
    var handled = true;
    switch (event.key) {
      case "ArrowLeft": orbit(-step, 0); break;
      case "ArrowRight": orbit(step, 0); break;
      case "ArrowUp": orbit(0, -step); break;
      case "ArrowDown": orbit(0, step); break;
      case "+": case "=": zoom(0.85); break;
      case "-": case "_": zoom(1 / 0.85); break;
      case "r": case "R": resetView(); break;
      default: handled = false;
    }
    if (handled) event.preventDefault();
  }

  // ------------------------------------------------------------------ scene

  function clearScene() {
    Object.keys(overlayObjects).forEach(function (name) {
      dispose(overlayObjects[name]);
    });
    overlayObjects = {};
    overlayBoxes = {};
    lineMaterials = [];
    if (scene) {
      scene.children.slice().forEach(function (child) {
        if (child.userData.meshcheck) dispose(child);
      });
    }
  }

  function dispose(object) {
    scene.remove(object);
    if (object.geometry) object.geometry.dispose();
    if (object.material) object.material.dispose();
  }

  function add(object, order) {
    object.userData.meshcheck = true;
    object.frustumCulled = false; // a NaN coordinate must not cull the whole object
    object.renderOrder = order;
    scene.add(object);
    return object;
  }

  function buildModel(mesh) {
    var positions = decode(mesh.positions, Float32Array);
    var indices = decode(mesh.indices, Uint32Array);
    var ShellType = { uint8: Uint8Array, uint16: Uint16Array, uint32: Uint32Array }[mesh.shell_type];
    var shells = decode(mesh.shells, ShellType || Uint32Array);
    var n = indices.length / 3;
    if (!n) return;
    // one vertex per corner: flat faces, each in its own shell's colour even where the
    // reduced display merged vertices of two shells
    var flat = new Float32Array(n * 9);
    var colours = new Uint8Array(n * 9);
    var palette = config.shell_colours || [[178, 190, 200]];
    for (var f = 0; f < n; f++) {
      var c = palette[shells[f] % palette.length];
      for (var k = 0; k < 3; k++) {
        var v = indices[3 * f + k] * 3;
        var o = 9 * f + 3 * k;
        flat[o] = positions[v];
        flat[o + 1] = positions[v + 1];
        flat[o + 2] = positions[v + 2];
        colours[o] = c[0];
        colours[o + 1] = c[1];
        colours[o + 2] = c[2];
      }
    }
    var geometry = new THREE.BufferGeometry();
    geometry.setAttribute("position", new THREE.BufferAttribute(flat, 3));
    geometry.setAttribute("normal", new THREE.BufferAttribute(faceNormals(flat), 3));
    geometry.setAttribute("color", new THREE.BufferAttribute(colours, 3, true));
    var material = new THREE.MeshLambertMaterial({
      vertexColors: true,
      side: THREE.DoubleSide,
      // the model steps back in depth so overlays on its surface always win
      polygonOffset: true,
      polygonOffsetFactor: 1,
      polygonOffsetUnits: 2,
    });
    add(new THREE.Mesh(geometry, material), 0);
  }

  // each corner gets its face's normal (flat faces; the back side is lit as seen)
  function faceNormals(flat) {
    var normals = new Float32Array(flat.length);
    for (var o = 0; o < flat.length; o += 9) {
      var ax = flat[o + 3] - flat[o], ay = flat[o + 4] - flat[o + 1], az = flat[o + 5] - flat[o + 2];
      var bx = flat[o + 6] - flat[o], by = flat[o + 7] - flat[o + 1], bz = flat[o + 8] - flat[o + 2];
      var nx = ay * bz - az * by, ny = az * bx - ax * bz, nz = ax * by - ay * bx;
      var l = Math.sqrt(nx * nx + ny * ny + nz * nz);
      if (!(l > 0) || !isFinite(l)) continue;
      for (var k = 0; k < 9; k += 3) {
        normals[o + k] = nx / l;
        normals[o + k + 1] = ny / l;
        normals[o + k + 2] = nz / l;
      }
    }
    return normals;
  }

  var patternMaterials = [];
  function pixelRatioUniforms(ratio) {
    patternMaterials.forEach(function (m) {
      m.uniforms.ratio.value = ratio;
    });
  }

  // unlit: every drawn fragment is exactly the palette colour (or a dark outline)
  var VERTEX = [
    "uniform float pointSize;",
    "uniform float ratio;",
    "void main() {",
    "  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);",
    "  gl_PointSize = pointSize * ratio;",
    "}",
  ].join("\n");
  var FRAGMENT = {
    diamond: [
      "uniform vec3 colour;",
      "void main() {",
      "  vec2 p = abs(gl_PointCoord - 0.5);",
      "  float d = p.x + p.y;",
      "  if (d > 0.5) discard;",
      "  gl_FragColor = vec4(d > 0.38 ? vec3(0.1) : colour, 1.0);",
      "}",
    ],
    hatched: [
      "uniform vec3 colour;",
      "uniform float ratio;",
      "void main() {",
      "  if (mod(gl_FragCoord.x + gl_FragCoord.y, 7.0 * ratio) >= 3.0 * ratio) discard;",
      "  gl_FragColor = vec4(colour, 1.0);",
      "}",
    ],
    striped: [
      "uniform vec3 colour;",
      "uniform float ratio;",
      "void main() {",
      "  if (mod(gl_FragCoord.x, 6.0 * ratio) >= 2.0 * ratio) discard;",
      "  gl_FragColor = vec4(colour, 1.0);",
      "}",
    ],
    banded: [
      "uniform vec3 colour;",
      "uniform float ratio;",
      "void main() {",
      "  if (mod(gl_FragCoord.y, 6.0 * ratio) >= 2.0 * ratio) discard;",
      "  gl_FragColor = vec4(colour, 1.0);",
      "}",
    ],
    dotted: [
      "uniform vec3 colour;",
      "uniform float ratio;",
      "void main() {",
      "  vec2 q = mod(gl_FragCoord.xy, 6.0 * ratio) - 3.0 * ratio;",
      "  float d = length(q) / ratio;",
      "  if (d > 2.2) discard;",
      "  gl_FragColor = vec4(d > 1.5 ? vec3(0.15) : colour, 1.0);",
      "}",
    ],
  };

  // a shaded class (thin walls): each triangle's value in [0, 1] (its thickness as a fraction
  // of the minimum wall) darkens its colour in SHADE_STEPS steps, as the PNG pictures do
  var SHADED_VERTEX = [
    "attribute float shade;",
    "varying float vShade;",
    "void main() {",
    "  vShade = shade;",
    "  gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);",
    "}",
  ].join("\n");
  var SHADED_STRIPED = [
    "uniform vec3 colour;",
    "uniform float ratio;",
    "uniform vec2 shadeRange;",
    "uniform float shadeSteps;",
    "varying float vShade;",
    "void main() {",
    "  if (mod(gl_FragCoord.x, 6.0 * ratio) >= 2.0 * ratio) discard;",
    "  float step = clamp(floor(vShade * shadeSteps), 0.0, shadeSteps - 1.0);",
    "  float f = shadeRange.x + (shadeRange.y - shadeRange.x) * step / (shadeSteps - 1.0);",
    "  gl_FragColor = vec4(colour * f, 1.0);",
    "}",
  ].join("\n");

  function patternMaterial(kind, colour, extra, shaded) {
    var ratio = renderer.getPixelRatio();
    var material = new THREE.ShaderMaterial({
      uniforms: {
        colour: { value: rgb(colour) },
        ratio: { value: ratio },
        pointSize: { value: 13 },
        shadeRange: { value: new THREE.Vector2(config.shade_range[0], config.shade_range[1]) },
        shadeSteps: { value: config.shade_steps },
      },
      vertexShader: shaded ? SHADED_VERTEX : VERTEX,
      fragmentShader: shaded ? SHADED_STRIPED : FRAGMENT[kind].join("\n"),
      side: THREE.DoubleSide,
    });
    Object.keys(extra || {}).forEach(function (k) {
      material[k] = extra[k];
    });
    patternMaterials.push(material);
    return material;
  }

  function boxOf(coordinates) {
    var lo = [Infinity, Infinity, Infinity];
    var hi = [-Infinity, -Infinity, -Infinity];
    for (var i = 0; i + 2 < coordinates.length; i += 3) {
      var x = coordinates[i], y = coordinates[i + 1], z = coordinates[i + 2];
      if (!(isFinite(x) && isFinite(y) && isFinite(z))) continue;
      if (x < lo[0]) lo[0] = x;
      if (y < lo[1]) lo[1] = y;
      if (z < lo[2]) lo[2] = z;
      if (x > hi[0]) hi[0] = x;
      if (y > hi[1]) hi[1] = y;
      if (z > hi[2]) hi[2] = z;
    }
    if (lo[0] > hi[0]) return null;
    var low = new THREE.Vector3().fromArray(lo);
    var high = new THREE.Vector3().fromArray(hi);
    return { center: low.clone().add(high).multiplyScalar(0.5), radius: high.distanceTo(low) / 2 };
  }

  function buildOverlay(overlay, order) {
    var coordinates = decode(overlay.coordinates, Float32Array);
    if (!coordinates.length) return;
    var style = styleOf(overlay.name);
    var object;
    if (overlay.kind === "lines") {
      var geometry = new THREE.LineSegmentsGeometry();
      geometry.setPositions(coordinates);
      var dashed = style.mark === "dashed line";
      var material = new THREE.LineMaterial({
        color: rgb(style.rgb),
        linewidth: config.line_width || 3,
        worldUnits: false,
        dashed: dashed,
      });
      if (dashed) {
        var dash = medianSegment(coordinates) / 4 || 1;
        material.dashSize = dash;
        material.gapSize = dash * 0.8;
      }
      lineMaterials.push(material);
      object = new THREE.LineSegments2(geometry, material);
      if (dashed) object.computeLineDistances();
    } else if (overlay.kind === "points") {
      var pg = new THREE.BufferGeometry();
      pg.setAttribute("position", new THREE.BufferAttribute(coordinates, 3));
      object = new THREE.Points(pg, patternMaterial("diamond", style.rgb, { depthTest: false }));
    } else {
      var tg = new THREE.BufferGeometry();
      tg.setAttribute("position", new THREE.BufferAttribute(coordinates, 3));
      var kind = { "dotted face": "dotted", "striped face": "striped", "banded face": "banded" }[
        style.mark
      ] || "hatched";
      var shade = overlay.shade ? decode(overlay.shade, Float32Array) : null;
      var shaded = !!shade && kind === "striped" && shade.length * 9 === coordinates.length;
      if (shaded) {
        var perVertex = new Float32Array(shade.length * 3);
        for (var s = 0; s < shade.length; s++) {
          perVertex[3 * s] = perVertex[3 * s + 1] = perVertex[3 * s + 2] = shade[s];
        }
        tg.setAttribute("shade", new THREE.BufferAttribute(perVertex, 1));
      }
      object = new THREE.Mesh(tg, patternMaterial(kind, style.rgb, null, shaded));
    }
    overlayObjects[overlay.name] = add(object, order);
    overlayBoxes[overlay.name] = boxOf(coordinates);
  }

  function medianSegment(c) {
    var lengths = [];
    for (var i = 0; i + 5 < c.length && lengths.length < 2000; i += 6) {
      var dx = c[i + 3] - c[i], dy = c[i + 4] - c[i + 1], dz = c[i + 5] - c[i + 2];
      var l = Math.sqrt(dx * dx + dy * dy + dz * dz);
      if (isFinite(l) && l > 0) lengths.push(l);
    }
    lengths.sort(function (a, b) { return a - b; });
    return lengths.length ? lengths[lengths.length >> 1] : 0;
  }

  function show(data) {
    current = data;
    if (webglFailed || !renderer) {
      explainFailure(data);
      return;
    }
    clearScene();
    patternMaterials = [];
    if (!data) return;
    buildModel(data.mesh);
    var names = [];
    (data.overlays || []).forEach(function (overlay) {
      var order = ORDER.indexOf(overlay.name);
      buildOverlay(overlay, 10 + (order < 0 ? ORDER.length : order));
      names.push(overlay.name);
    });
    var low = new THREE.Vector3().fromArray(data.bounds[0]);
    var high = new THREE.Vector3().fromArray(data.bounds[1]);
    var radius = data.radius > 0 ? data.radius : high.distanceTo(low) / 2;
    model = { center: low.clone().add(high).multiplyScalar(0.5), radius: radius > 0 ? radius : 1 };
    updateLegend(data);
    resize();
    resetView();
  }

  function updateLegend(data) {
    var byName = {};
    (data.overlays || []).forEach(function (o) {
      byName[o.name] = o;
    });
    var toggles = viewerEl.querySelectorAll("label.toggle");
    Array.prototype.forEach.call(toggles, function (label) {
      var name = label.getAttribute("data-overlay");
      var o = byName[name];
      label.hidden = !o;
      var input = label.querySelector("input");
      if (o) {
        input.checked = true;
        var count = label.querySelector(".count");
        count.textContent =
          "(" + o.found + (o.drawn < o.found ? ", " + o.drawn + " drawn" : "") + ")";
      }
    });
    var shells = document.getElementById("mc-shells");
    if (shells) {
      var n = data.mesh.n_shells;
      shells.textContent = n + (n === 1 ? " shell" : " shells") + " of the model, coloured in turn";
    }
  }

  function setVisible(name, visible) {
    var object = overlayObjects[name];
    if (object) object.visible = visible;
    draw();
  }

  // ------------------------------------------------------------------ findings and files

  function classOfCode(code) {
    var codes = config.overlay_codes || {};
    for (var name in codes) {
      if (codes[name].indexOf(code) >= 0) return name;
    }
    return null;
  }

  function frameCode(code) {
    if (!renderer || !model) return;
    var name = classOfCode(code);
    var box = name && overlayBoxes[name];
    if (box) {
      var toggle = viewerEl.querySelector('input[data-overlay="' + name + '"]');
      if (toggle && !toggle.checked) {
        toggle.checked = true;
        setVisible(name, true);
      }
      // a single point or a tiny hole still gets some of the model around it
      frame(box.center, Math.max(box.radius, model.radius * 0.04), true);
    } else {
      frame(model.center, model.radius, true);
    }
    stage.focus({ preventScroll: false });
  }

  function sectionOf(index) {
    // sections are "mc-file-N" and the address says "#file-N": no anchor to jump to
    return document.getElementById("mc-file-" + index);
  }

  function select(index) {
    var section = sectionOf(index);
    if (!section) return;
    var sections = document.querySelectorAll("section.file");
    Array.prototype.forEach.call(sections, function (s) {
      s.hidden = s !== section;
    });
    var rows = document.querySelectorAll(".file-list li[data-file]");
    Array.prototype.forEach.call(rows, function (row) {
      if (row.getAttribute("data-file") === String(index)) row.setAttribute("aria-current", "true");
      else row.removeAttribute("aria-current");
    });
    var payloadId = section.getAttribute("data-payload");
    var slot = section.querySelector(".viewer-slot");
    if (payloadId && slot && viewerEl) {
      slot.insertBefore(viewerEl, slot.firstChild);
      viewerEl.hidden = false;
      show(readJSON(payloadId));
    } else if (viewerEl) {
      viewerEl.hidden = true;
    }
  }

  function indexFromHash() {
    var m = /^#file-(\d+)$/.exec(window.location.hash || "");
    return m ? Number(m[1]) : null;
  }

  function wire() {
    document.addEventListener("click", function (event) {
      if (!event.target.closest) return;
      var button = event.target.closest("button.frame");
      if (button) frameCode(button.getAttribute("data-code"));
      // a file of the list: shown in place, the page not scrolled to its anchor
      var link = event.target.closest(".file-list a[data-file]");
      if (link && !event.ctrlKey && !event.metaKey && !event.shiftKey) {
        event.preventDefault();
        try {
          history.pushState(null, "", "#file-" + link.getAttribute("data-file"));
        } catch (e) {
          /* a browser that refuses pushState on file: pages still shows the file */
        }
        select(Number(link.getAttribute("data-file")));
      }
    });
    window.addEventListener("popstate", function () {
      var index = indexFromHash();
      if (index !== null) select(index);
    });
    window.addEventListener("hashchange", function () {
      var index = indexFromHash();
      if (index !== null) select(index);
    });
    if (!viewerEl) return;
    viewerEl.addEventListener("change", function (event) {
      var name = event.target.getAttribute && event.target.getAttribute("data-overlay");
      if (name) setVisible(name, event.target.checked);
    });
    var reset = document.getElementById("mc-reset");
    if (reset) reset.addEventListener("click", resetView);
    stage.addEventListener("keydown", onKey);
    if (window.ResizeObserver) new ResizeObserver(resize).observe(stage);
    else window.addEventListener("resize", resize);
  }

  function start() {
    if (!viewerEl) {
      // no file of the page has a model to draw
      body.dataset.meshcheckViewer = "ready";
      return;
    }
    wire();
    try {
      createRenderer();
    } catch (e) {
      renderer = null;
      fail(e && e.message ? e.message : String(e));
    }
    var index = indexFromHash();
    select(index !== null ? index : config.selected || 0);
  }

  try {
    start();
  } catch (e) {
    fail(e && e.message ? e.message : String(e));
  }
})();
