// blend12, by hand: a smooth union of twelve primitives on a ground plane.
// Scene: bench/data/blend12.json.  Tracing and shading: sdfc's rules.

const float INV_L = 1.0;  // 1 / Lipschitz bound of map()

const vec3 EYE = vec3(2.6, 1.6, 3.4);
const vec3 TARGET = vec3(0.0, 0.0, 0.0);

const float BLEND = 0.25;  // smooth-union radius

float sdTorus(vec3 p, float R, float r) { return length(vec2(length(p.xz) - R, p.y)) - r; }

// Polynomial smooth minimum, correction r h^3 / 6.
float smin(float a, float b, float r) {
    float h = max(r - abs(a - b), 0.0) / r;
    return min(a, b) - r * h * h * h / 6.0;
}

// The twelve parts, in the scene's order.
float d0(vec3 p) { return length(p) - 0.55; }
float d1(vec3 p) { return length(p - vec3(0.75, 0.25, 0.1)) - 0.4; }
float d2(vec3 p) { return length(p - vec3(-0.7, 0.3, 0.2)) - 0.35; }
float d3(vec3 p) { return sdBox(p - vec3(0.0, 0.75, -0.2), vec3(0.3)); }
float d4(vec3 p) { return sdCapsule(p, vec3(-0.9, -0.5, 0.3), vec3(-0.3, -0.7, 0.7), 0.18); }
float d5(vec3 p) { return sdTorus(p - vec3(0.6, -0.55, 0.4), 0.45, 0.12); }
float d6(vec3 p) { return length(p - vec3(0.2, -0.3, 0.8)) - 0.3; }
float d7(vec3 p) { return sdRoundBox(p - vec3(-0.4, -0.6, -0.5), vec3(0.25, 0.15, 0.25), 0.08); }
float d8(vec3 p) { return sdCylinder(p - vec3(0.9, -0.4, -0.4), 0.18, 0.45); }
float d9(vec3 p) { return length(p - vec3(-0.2, 1.1, 0.3)) - 0.28; }
float d10(vec3 p) { return sdCapsule(p, vec3(0.4, 0.6, 0.5), vec3(1.0, 0.9, 0.0), 0.13); }
float d11(vec3 p) { return (length((p - vec3(-1.05, 0.0, -0.3)) / vec3(0.35, 0.2, 0.3)) - 1.0) * 0.2; }

float map(vec3 p) {
    float d = smin(d0(p), d1(p), BLEND);
    d = smin(d, d2(p), BLEND);
    d = smin(d, d3(p), BLEND);
    d = smin(d, d4(p), BLEND);
    d = smin(d, d5(p), BLEND);
    d = smin(d, d6(p), BLEND);
    d = smin(d, d7(p), BLEND);
    d = smin(d, d8(p), BLEND);
    d = smin(d, d9(p), BLEND);
    d = smin(d, d10(p), BLEND);
    d = smin(d, d11(p), BLEND);
    return min(p.y + 1.0, d);
}

// Blend colour c in with weight 1 - w, w from how much nearer the blend so far is.
void blendIn(inout float d, inout vec3 col, float e, vec3 c) {
    float w = clamp(0.5 + 0.5 * (e - d) / BLEND, 0.0, 1.0);
    col = c * (1.0 - w) + col * w;
    d = smin(d, e, BLEND);
}

// Colour at p, once per pixel: the blend's colours mixed along the fold, or the ground's.
vec3 material(vec3 p) {
    float d = d0(p);
    vec3 col = vec3(0.9, 0.35, 0.3);
    blendIn(d, col, d1(p), vec3(0.95, 0.7, 0.25));
    blendIn(d, col, d2(p), vec3(0.35, 0.6, 0.9));
    blendIn(d, col, d3(p), vec3(0.4, 0.8, 0.45));
    blendIn(d, col, d4(p), vec3(0.8, 0.5, 0.85));
    blendIn(d, col, d5(p), vec3(0.9, 0.85, 0.4));
    blendIn(d, col, d6(p), vec3(0.3, 0.75, 0.75));
    blendIn(d, col, d7(p), vec3(0.75, 0.75, 0.8));
    blendIn(d, col, d8(p), vec3(0.6, 0.4, 0.3));
    blendIn(d, col, d9(p), vec3(0.95, 0.5, 0.6));
    blendIn(d, col, d10(p), vec3(0.5, 0.9, 0.3));
    blendIn(d, col, d11(p), vec3(0.3, 0.45, 0.8));
    return p.y + 1.0 < d ? vec3(0.5, 0.5, 0.48) : col;
}

// The tracer and shading: tracer.glsl, appended by the benchmark.
