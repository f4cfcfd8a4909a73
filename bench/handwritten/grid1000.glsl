// grid1000, by hand: 1,000 spheres and boxes over a ground plane, found
// through a uniform grid of 22^3 cells over [-2.72, 2.72]^3.
// Scene: grid_scene() of bench/bench_handwritten.py; iChannel0: its
// grid_channel() (float RGBA, read with texelFetch):
//   texel (x + 22 y, z): cell (x, y, z) -> (first texel x, row, entries, 0);
//   from that texel on, two texels per entry: (centre, kind: 0 sphere, 1 box)
//   and (radius or half size, palette index).
// Tracing and shading: sdfc's rules.

const float EPS = 0.001;
const float TMAX = 100.0;
const int STEPS = 256;
const int SHADOW_STEPS = 48;
const float INV_L = 1.0;  // 1 / Lipschitz bound of map()
const float AMBIENT = 0.25;

const vec3 EYE = vec3(0.0, 2.5, 7.5);
const vec3 TARGET = vec3(0.0, 0.0, 0.0);
const float TAN_HALF_FOV = 0.41421356;  // 45 degrees

const vec3 SUN_DIR = normalize(vec3(0.6, 0.9, 0.4));
const vec3 SUN_COL = vec3(1.0, 0.95, 0.85);
const vec3 LAMP_POS = vec3(-3.0, 2.5, 2.0);
const vec3 LAMP_COL = vec3(0.225, 0.275, 0.45);

const float GRID_LO = -2.72;
const float CELL = 0.2473;
const int DIM = 22;
// The field is sdfc's for this union (sdfc/accel.py): with H the children's
// hull HULL_LO..HULL_HI, B sdfc's grid box BOX_LO..BOX_HI and e the signed
// distance to B, |p - H| outside B and min(exact union, max(|p - H|,
// STITCH - e)) inside it, a lower bound that is exact near the surface.
// Soft shadows read that bound, so it is the same here; this grid covers B.
const vec3 BOX_LO = vec3(-2.643814, -2.638793, -2.6449022);
const vec3 BOX_HI = vec3(2.7108173, 2.7158384, 2.7097292);
const vec3 HULL_LO = vec3(-2.143814, -2.138793, -2.1449022);
const vec3 HULL_HI = vec3(2.141118, 2.1347525, 2.1231308);
const float STITCH = 0.5;

const vec3 PALETTE[5] = vec3[5](vec3(0.9, 0.35, 0.3), vec3(0.95, 0.75, 0.25),
                                vec3(0.35, 0.6, 0.9), vec3(0.4, 0.8, 0.45),
                                vec3(0.8, 0.5, 0.85));

float sdBox(vec3 p, vec3 b) {
    vec3 q = abs(p) - b;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0));
}

// The bound max(|p - H|, STITCH - e) inside B (where `list` is then the
// entry of the point's cell: first texel x, row, count), or -|p - H| - 1
// outside it.
float gridCell(vec3 p, out ivec3 list) {
    float hull = length(max(max(HULL_LO - p, p - HULL_HI), 0.0));
    float e = sdBox(p - 0.5 * (BOX_LO + BOX_HI), 0.5 * (BOX_HI - BOX_LO));
    if (e > 0.0) return -hull - 1.0;
    ivec3 c = min(ivec3((p - GRID_LO) / CELL), ivec3(DIM - 1));
    list = ivec3(texelFetch(iChannel0, ivec2(c.x + DIM * c.y, c.z), 0).xyz);
    return max(hull, STITCH - e);
}

float dChildren(vec3 p) {
    ivec3 list;
    float bound = gridCell(p, list);
    if (bound < 0.0) return -bound - 1.0;
    float d = 1e10;
    ivec2 at = list.xy;
    for (int k = 0; k < list.z; k++) {
        vec4 a = texelFetch(iChannel0, at, 0);
        vec4 b = texelFetch(iChannel0, at + ivec2(1, 0), 0);
        at.x += 2;
        vec3 q = p - a.xyz;
        d = min(d, a.w < 0.5 ? length(q) - b.x : sdBox(q, b.xyz));
    }
    return min(d, bound);
}

float map(vec3 p) { return min(p.y + 2.3, dChildren(p)); }

// Colour of the nearest child (the later one on a tie), or the ground's.
vec3 material(vec3 p) {
    float ground = p.y + 2.3;
    ivec3 list;
    if (gridCell(p, list) < 0.0) return vec3(0.5, 0.5, 0.48);
    float d = 1e10;
    int color = 0;
    ivec2 at = list.xy;
    for (int k = 0; k < list.z; k++) {
        vec4 a = texelFetch(iChannel0, at, 0);
        vec4 b = texelFetch(iChannel0, at + ivec2(1, 0), 0);
        at.x += 2;
        vec3 q = p - a.xyz;
        float e = a.w < 0.5 ? length(q) - b.x : sdBox(q, b.xyz);
        if (e <= d) { d = e; color = int(b.w); }
    }
    return ground < d ? vec3(0.5, 0.5, 0.48) : PALETTE[color];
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
