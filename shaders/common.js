  // ---- shared by sdfc's two pages (shaders/common.js, put in each page by
  // sdfc.glsl.export.common_script): the orbit camera, the same maths as
  // sdfc.glsl.export.orbit_camera with its numbers (ORBIT), and the frame an
  // animation shows at a time.
  const ORBIT = @SDC_ORBIT@;

  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
  const mul = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                           a[0] * b[1] - a[1] * b[0]];
  const normalize = (a) => mul(a, 1 / Math.sqrt(dot(a, a)));
  const clamp = (x, lo, hi) => Math.min(Math.max(x, lo), hi);

  // v turned `angle` radians about the unit vector `axis` (Rodrigues).
  function rotate(v, axis, angle) {
    const c = Math.cos(angle);
    return add(add(mul(v, c), mul(cross(axis, v), Math.sin(angle))),
               mul(axis, dot(axis, v) * (1 - c)));
  }

  // Radians of the eye above the plane through the target across `cam.up`.
  function elevation(cam) {
    const offset = sub(cam.eye, cam.target);
    return Math.asin(clamp(dot(offset, normalize(cam.up)) / Math.sqrt(dot(offset, offset)),
                           -1, 1));
  }

  // Camera uniforms of `cam` (sdfc's page camera: eye, target, up, its
  // uniforms and tan_half_fov) turned `yaw` radians about its up vector,
  // tilted `pitch` radians up and at `zoom` times the distance to the target.
  function cameraUniforms(cam, view) {
    if (view.yaw === 0 && view.pitch === 0 && view.zoom === 1) {
      return {sdc_cam_pos: cam.eye, sdc_cam_right: cam.right, sdc_cam_up: cam.cam_up,
              sdc_cam_forward: cam.forward};
    }
    const up = normalize(cam.up);
    let offset = sub(cam.eye, cam.target);
    const elev = elevation(cam);
    const tilt = clamp(elev + view.pitch, Math.min(-ORBIT.limit, elev),
                       Math.max(ORBIT.limit, elev)) - elev;
    offset = rotate(offset, normalize(cross(offset, up)), tilt);
    offset = rotate(offset, up, view.yaw);
    const eye = add(cam.target, mul(offset, view.zoom));
    const forward = normalize(sub(cam.target, eye));
    const right = normalize(cross(forward, cam.up));
    return {sdc_cam_pos: eye, sdc_cam_right: mul(right, cam.tan_half_fov),
            sdc_cam_up: mul(cross(right, forward), cam.tan_half_fov), sdc_cam_forward: forward};
  }

  // A drag of (dx, dy) pixels over a view `size` pixels high: a drag across
  // the height is ORBIT.turn of yaw and ORBIT.tilt of pitch, the elevation
  // kept within ORBIT.limit of the horizon.
  function dragView(view, cam, dx, dy, size) {
    const elev = elevation(cam);
    view.yaw -= ORBIT.turn * dx / size;
    view.pitch = clamp(view.pitch + ORBIT.tilt * dy / size, -ORBIT.limit - elev,
                       ORBIT.limit - elev);
  }

  // The wheel: positive deltaY moves out, by exp(ORBIT.zoom_rate * deltaY).
  function zoomView(view, deltaY) {
    view.zoom = clamp(view.zoom * Math.exp(ORBIT.zoom_rate * deltaY), ORBIT.zoom_min,
                      ORBIT.zoom_max);
  }

  // The index in `anim.frames` shown `seconds` after the start of an
  // animation played in a loop, each frame for 1 / anim.fps seconds; a
  // frame's own time shows it despite rounding (sdfc.glsl.export.frame_index).
  function frameIndex(anim, seconds) {
    const n = anim.frames.length;
    const i = Math.floor(seconds * anim.fps + 1e-6) % n;
    return i < 0 ? i + n : i;
  }

  // The value `program` holds for the uniform `name` (every element of an
  // array), as a flat list of numbers: for tests and the console.
  function uniformValues(gl, program, name) {
    const out = [];
    for (let i = 0; ; i++) {
      let loc = gl.getUniformLocation(program, name + "[" + i + "]");
      if (!loc && i === 0) loc = gl.getUniformLocation(program, name);
      if (!loc) break;
      const v = gl.getUniform(program, loc);  // a number, a boolean or a typed array
      out.push(...(typeof v === "object" ? Array.from(v) : [v]).map(Number));
    }
    return out;
  }

  // Drag turns the view about cameraOf() (nothing while it is null), the
  // wheel zooms, a double-click goes back home; redraw() after each change.
  function orbitControls(canvas, view, cameraOf, redraw) {
    let drag = null;
    canvas.addEventListener("pointerdown", (e) => {
      drag = {x: e.clientX, y: e.clientY};
      canvas.setPointerCapture(e.pointerId);
      canvas.style.cursor = "grabbing";
    });
    canvas.addEventListener("pointermove", (e) => {
      const cam = drag && cameraOf();
      if (!cam) return;
      dragView(view, cam, e.clientX - drag.x, e.clientY - drag.y,
               Math.max(canvas.clientHeight, 1));
      drag = {x: e.clientX, y: e.clientY};
      redraw();
    });
    const release = () => { drag = null; canvas.style.cursor = "grab"; };
    canvas.addEventListener("pointerup", release);
    canvas.addEventListener("pointercancel", release);
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      zoomView(view, e.deltaY);
      redraw();
    }, {passive: false});
    canvas.addEventListener("dblclick", () => {
      view.yaw = 0; view.pitch = 0; view.zoom = 1; redraw();
    });
  }
