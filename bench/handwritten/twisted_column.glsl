// twisted_column, by hand: a twisted pair of rounded bars between two slabs.
// Scene: scenes/twisted_column.json.  Tracing and shading: sdfc's rules.

const float EPS = 0.001;
const float TMAX = 100.0;
const int STEPS = 256;
const int SHADOW_STEPS = 48;
// 1 / Lipschitz bound of the twist, k r / 2 + sqrt(1 + (k r / 2)^2) with
// k = 90 degrees (pi / 2 rad) per unit and r = 0.55 (the column's radius
// about the axis).
const float INV_L = 0.65734144;
const float AMBIENT = 0.25;

const vec3 EYE = vec3(2.6, 1.2, 3.4);
const vec3 TARGET = vec3(0.0, 0.1, 0.0);
const float TAN_HALF_FOV = 0.41421356;  // 45 degrees

const vec3 SUN_DIR = normalize(vec3(0.6, 0.9, 0.4));
const vec3 SUN_COL = vec3(1.0, 0.95, 0.85);
const vec3 LAMP_POS = vec3(-3.0, 2.5, 2.0);
const vec3 LAMP_COL = vec3(0.225, 0.275, 0.45);

const float TWIST = 1.5707964;  // radians per unit
const float RADIUS = 0.55;
const float R45 = 0.70710677;

float sdRoundBox(vec3 p, vec3 b, float r) {
    vec3 q = abs(p) - b + r;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0)) - r;
}

float smin(float a, float b, float r) {
    float h = max(r - abs(a - b), 0.0) / r;
    return min(a, b) - r * h * h * h / 6.0;
}

float dGround(vec3 p) { return p.y + 1.2; }
float dBase(vec3 p) { return sdRoundBox(p - vec3(0.0, -1.05, 0.0), vec3(0.55, 0.15, 0.55), 0.05); }
float dTop(vec3 p) { return sdRoundBox(p - vec3(0.0, 1.45, 0.0), vec3(0.5, 0.125, 0.5), 0.05); }

// Two bars at 45 degrees, twisted about the y axis: the point is clamped to
// the twisted region (radius RADIUS), turned by -TWIST y, and the distance
// is at least the one to that region.
float dColumn(vec3 p) {
    vec2 xz = p.xz;
    float r = length(xz);
    if (r > RADIUS) xz *= RADIUS / r;
    float a = -TWIST * p.y;
    float c = cos(a), s = sin(a);
    vec3 q = vec3(c * xz.x + s * xz.y, p.y - 0.2, c * xz.y - s * xz.x);
    vec3 q45 = vec3(R45 * (q.x - q.z), q.y, R45 * (q.x + q.z));
    vec3 bar = vec3(0.275, 1.15, 0.275);
    float d = smin(sdRoundBox(q, bar, 0.08), sdRoundBox(q45, bar, 0.08), 0.08);
    return max(d, r - RADIUS);
}

float map(vec3 p) {
    return min(min(dGround(p), dBase(p)), min(dTop(p), dColumn(p)));
}

vec3 material(vec3 p) {
    float d = dGround(p);
    vec3 c = vec3(0.5, 0.5, 0.48);
    float e;
    e = dBase(p);   if (e <= d) { d = e; c = vec3(0.85, 0.82, 0.75); }
    e = dTop(p);    if (e <= d) { d = e; c = vec3(0.85, 0.82, 0.75); }
    e = dColumn(p); if (e <= d) { d = e; c = vec3(0.8, 0.55, 0.35); }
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
