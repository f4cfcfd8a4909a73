// noisy_rock, by hand: three smoothly joined ellipsoids displaced by four
// octaves of gradient noise, on a ground plane.
// Scene: scenes/noisy_rock.json.  Tracing and shading: sdfc's rules; the
// noise is sdfc's (an integer hash of the lattice point, 12 gradients).

// 1 / Lipschitz bound: 1 + amplitude * frequency * (noise bound) summed over
// the octaves, as sdfc declares it for this displacement.
const float INV_L = 0.19948931;

const vec3 EYE = vec3(2.4, 1.3, 3.0);
const vec3 TARGET = vec3(0.0, 0.0, 0.0);

const float AMPLITUDE = 0.12;
const float FREQUENCY = 2.2;
const uint SEED = 3u;

// The lattice hash mixes in x, then y, then z, so the eight corners of a
// cell share their first stages: 2 + 4 + 8 mixes instead of 8 x 3.
vec3 grad(uint h) {
    uint k = h % 12u;
    vec2 s = vec2((k & 1u) == 0u ? 1.0 : -1.0, (k & 2u) == 0u ? 1.0 : -1.0);
    k >>= 2;
    return k == 0u ? vec3(s, 0.0) : (k == 1u ? vec3(s.x, 0.0, s.y) : vec3(0.0, s));
}

float noise(vec3 p, uint seed) {
    vec3 i = floor(p);
    vec3 f = p - i;
    uvec3 c = uvec3(ivec3(i));
    vec3 w = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);

    uint h = seed * 747796405u + 2891336453u;
    uvec2 hx = uvec2(h) ^ (uvec2(c.x, c.x + 1u) * 1597334677u);
    hx = (hx ^ (hx >> 16)) * 2246822519u;
    // corners (x, y): 00, 10, 01, 11
    uvec4 hy = hx.xyxy ^ (uvec4(c.y, c.y, c.y + 1u, c.y + 1u) * 3812015801u);
    hy = (hy ^ (hy >> 13)) * 3266489917u;
    uvec4 h0 = hy ^ uvec4(c.z * 2798796415u);
    uvec4 h1 = hy ^ uvec4((c.z + 1u) * 2798796415u);
    h0 = (h0 ^ (h0 >> 16)) * 2246822519u;
    h1 = (h1 ^ (h1 >> 16)) * 2246822519u;
    h0 ^= h0 >> 13;
    h1 ^= h1 >> 13;

    vec3 g = f - vec3(0.0, 0.0, 1.0);
    vec4 lo = vec4(dot(grad(h0.x), f),
                   dot(grad(h0.z), f - vec3(0.0, 1.0, 0.0)),
                   dot(grad(h1.x), g),
                   dot(grad(h1.z), g - vec3(0.0, 1.0, 0.0)));
    vec4 hi = vec4(dot(grad(h0.y), f - vec3(1.0, 0.0, 0.0)),
                   dot(grad(h0.w), f - vec3(1.0, 1.0, 0.0)),
                   dot(grad(h1.y), g - vec3(1.0, 0.0, 0.0)),
                   dot(grad(h1.w), g - vec3(1.0, 1.0, 0.0)));
    vec4 x = mix(lo, hi, w.x);            // (y, z): 00, 10, 01, 11
    vec2 y = mix(x.xz, x.yw, w.y);
    return mix(y.x, y.y, w.z);
}

float fbm(vec3 p) {
    float total = 0.0;
    float amp = 1.0;
    for (int o = 0; o < 4; o++) {
        total += amp * noise(p, SEED + uint(o));
        amp *= 0.5;
        p *= 2.0;
    }
    return total;
}

float smin(float a, float b, float r) {
    float h = max(r - abs(a - b), 0.0) / r;
    return min(a, b) - r * h * h * h / 6.0;
}

float sdEllipsoid(vec3 p, vec3 r, float rmin) { return (length(p / r) - 1.0) * rmin; }

float dRock(vec3 p) {
    float d = smin(sdEllipsoid(p, vec3(1.1, 0.65, 0.8), 0.65),
                   sdEllipsoid(p - vec3(0.6, 0.35, 0.2), vec3(0.6, 0.5, 0.55), 0.5), 0.3);
    d = smin(d, length(p - vec3(-0.55, -0.3, 0.5)) - 0.45, 0.3);
    return d + AMPLITUDE * fbm(p * FREQUENCY);
}

float map(vec3 p) { return min(p.y + 0.8, dRock(p)); }

vec3 material(vec3 p) {
    return dRock(p) <= p.y + 0.8 ? vec3(0.55, 0.5, 0.45) : vec3(0.45, 0.5, 0.42);
}

// The tracer and shading: tracer.glsl, appended by the benchmark.
