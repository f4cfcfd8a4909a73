// showcase, by hand: CSG primitives on a ground plane.
// Scene: scenes/showcase.json.  Tracing and shading: sdfc's rules.

const float INV_L = 1.0;  // 1 / Lipschitz bound of map()

const vec3 EYE = vec3(3.2, 2.2, 4.6);
const vec3 TARGET = vec3(0.0, -0.3, 0.0);

// Inverse rotation of the torus (60 degrees about (1, 0, 0.3)), by rows.
const mat3 TORUS_ROT = mat3(0.9587156, 0.24885057, 0.13761468,
                            -0.24885057, 0.5, 0.8295019,
                            0.13761468, -0.8295019, 0.5412844);

// The seven parts, in the scene's order.
float dGround(vec3 p) { return p.y + 1.0; }
float dHollow(vec3 p) { return max(sdRoundBox(p, vec3(0.65), 0.15), 0.8 - length(p)); }
float dTorus(vec3 p) {
    vec3 q = (p - vec3(-1.8, -0.4, 0.2)) * TORUS_ROT;
    return length(vec2(length(q.xz) - 0.5, q.y)) - 0.15;
}
float dLens(vec3 p) {
    vec3 q = (p - vec3(1.7, -0.3, 0.4)) / 0.7;
    return 0.7 * max(length(q) - 1.0, sdBox(q, vec3(0.8)));
}
float dCapsule(vec3 p) { return sdCapsule(p, vec3(-0.6, -0.8, 1.5), vec3(0.7, -0.5, 1.6), 0.2); }
float dCylinder(vec3 p) { return sdCylinder(p - vec3(0.3, -0.55, -1.8), 0.35, 0.45); }
float dDisc(vec3 p) {
    vec3 q = p - vec3(-0.9, -0.95, -1.3);
    return length(vec2(max(length(q.xz) - 0.5, 0.0), q.y)) - 0.05;
}

float map(vec3 p) {
    float d = min(dGround(p), dHollow(p));
    d = min(d, dTorus(p));
    d = min(d, dLens(p));
    d = min(d, dCapsule(p));
    d = min(d, dCylinder(p));
    return min(d, dDisc(p));
}

// Colour of the nearest part (the later one on a tie), once per pixel.
vec3 material(vec3 p) {
    float d = dGround(p);
    vec3 c = vec3(0.5, 0.5, 0.48);
    float e;
    e = dHollow(p);   if (e <= d) { d = e; c = vec3(0.85, 0.3, 0.25); }
    e = dTorus(p);    if (e <= d) { d = e; c = vec3(0.95, 0.75, 0.2); }
    e = dLens(p);     if (e <= d) { d = e; c = vec3(0.3, 0.6, 0.9); }
    e = dCapsule(p);  if (e <= d) { d = e; c = vec3(0.4, 0.8, 0.4); }
    e = dCylinder(p); if (e <= d) { d = e; c = vec3(0.7, 0.5, 0.85); }
    e = dDisc(p);     if (e <= d) { d = e; c = vec3(0.25, 0.3, 0.35); }
    return c;
}

// The tracer and shading: tracer.glsl, appended by the benchmark.
