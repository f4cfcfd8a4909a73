// showcase, by hand: CSG primitives on a ground plane.
// Scene: scenes/showcase.json.  Tracing and shading: sdfc's rules.

const float EPS = 0.001;
const float TMAX = 100.0;
const int STEPS = 256;
const int SHADOW_STEPS = 48;
const float INV_L = 1.0;  // 1 / Lipschitz bound of map()
const float AMBIENT = 0.25;

const vec3 EYE = vec3(3.2, 2.2, 4.6);
const vec3 TARGET = vec3(0.0, -0.3, 0.0);
const float TAN_HALF_FOV = 0.41421356;  // 45 degrees

const vec3 SUN_DIR = normalize(vec3(0.6, 0.9, 0.4));
const vec3 SUN_COL = vec3(1.0, 0.95, 0.85);
const vec3 LAMP_POS = vec3(-3.0, 2.5, 2.0);
const vec3 LAMP_COL = vec3(0.225, 0.275, 0.45);

// Inverse rotation of the torus (60 degrees about (1, 0, 0.3)), by rows.
const mat3 TORUS_ROT = mat3(0.9587156, 0.24885057, 0.13761468,
                            -0.24885057, 0.5, 0.8295019,
                            0.13761468, -0.8295019, 0.5412844);

float sdBox(vec3 p, vec3 b) {
    vec3 q = abs(p) - b;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0));
}

float sdRoundBox(vec3 p, vec3 b, float r) {
    vec3 q = abs(p) - b + r;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0)) - r;
}

float sdCapsule(vec3 p, vec3 a, vec3 b, float r) {
    vec3 pa = p - a, ba = b - a;
    float h = clamp(dot(pa, ba) / dot(ba, ba), 0.0, 1.0);
    return length(pa - ba * h) - r;
}

float sdCylinder(vec3 p, float r, float hh) {
    vec2 d = abs(vec2(length(p.xz), p.y)) - vec2(r, hh);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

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

vec3 calcNormal(vec3 p, float h) {
    vec3 g = vec3(map(p + vec3(h, 0.0, 0.0)) - map(p - vec3(h, 0.0, 0.0)),
                  map(p + vec3(0.0, h, 0.0)) - map(p - vec3(0.0, h, 0.0)),
                  map(p + vec3(0.0, 0.0, h)) - map(p - vec3(0.0, 0.0, h)));
    return normalize(g);
}

float softShadow(vec3 ro, vec3 rd, float tmax) {
    float res = 1.0;
    float t = 0.02;
    for (int i = 0; i < SHADOW_STEPS; i++) {
        float h = map(ro + rd * t);
        res = min(res, 8.0 * h / t);
        t += clamp(abs(h) * INV_L, 0.01, 0.5);
        if (h < EPS * t) return 0.0;
        if (t > tmax) break;
    }
    return clamp(res, 0.0, 1.0);
}

float ambientOcclusion(vec3 p, vec3 n) {
    float occ = 0.0;
    float w = 1.0;
    for (int k = 0; k < 5; k++) {
        float h = 0.01 + 0.03 * float(k);
        occ += (h - map(p + n * h)) * w;
        w *= 0.75;
    }
    return clamp(1.0 - 3.0 * occ, 0.0, 1.0);
}

vec3 light(vec3 l, vec3 col, float shade, vec3 n, vec3 rd, vec3 base) {
    float dif = max(dot(n, l), 0.0);
    float spe = 0.3 * pow(max(dot(n, normalize(l - rd)), 0.0), 32.0);
    return (base * dif + spe) * col * shade;
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    vec2 uv = (2.0 * fragCoord - iResolution.xy) / iResolution.y;
    vec3 fw = normalize(TARGET - EYE);
    vec3 rt = normalize(cross(fw, vec3(0.0, 1.0, 0.0)));
    vec3 up = cross(rt, fw);
    vec3 rd = normalize(fw + TAN_HALF_FOV * (uv.x * rt + uv.y * up));

    float t = 0.0;
    bool hit = false;
    for (int i = 0; i < STEPS; i++) {
        float d = map(EYE + rd * t);
        if (abs(d) < EPS * t) { hit = true; break; }
        t += abs(d) * INV_L;
        if (t > TMAX) break;
    }

    vec3 col = mix(vec3(0.9, 0.92, 0.95), vec3(0.55, 0.7, 0.9), 0.5 + 0.5 * rd.y);
    if (hit) {
        vec3 p = EYE + rd * t;
        float h = max(EPS * t, 1e-4);
        vec3 n = calcNormal(p, h);
        vec3 base = material(p);
        vec3 sp = p + n * (2.0 * h);
        vec3 lamp = LAMP_POS - sp;
        vec3 c = light(SUN_DIR, SUN_COL, softShadow(sp, SUN_DIR, TMAX), n, rd, base);
        c += light(normalize(LAMP_POS - p), LAMP_COL,
                   softShadow(sp, normalize(lamp), length(lamp)), n, rd, base);
        c += base * AMBIENT * ambientOcclusion(p, n);
        col = pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2));
    }
    fragColor = vec4(col, 1.0);
}
