// The tracing and shading every hand-written twin shares, appended to each
// (bench_handwritten.py): the twin defines INV_L (1 / its Lipschitz bound),
// EYE, TARGET, map() and material(); these are the tracer's settings and the
// lights, which every benchmark scene shares.

const float EPS = 0.001;
const float TMAX = 100.0;
const int STEPS = 256;
const int SHADOW_STEPS = 48;
const float AMBIENT = 0.25;
const float TAN_HALF_FOV = 0.41421356;  // 45 degrees
const vec3 SUN_DIR = normalize(vec3(0.6, 0.9, 0.4));
const vec3 SUN_COL = vec3(1.0, 0.95, 0.85);
const vec3 LAMP_POS = vec3(-3.0, 2.5, 2.0);
const vec3 LAMP_COL = vec3(0.225, 0.275, 0.45);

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
