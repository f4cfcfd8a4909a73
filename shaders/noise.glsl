// Gradient noise with a 32-bit integer hash (sdfc/ops/noise.py is its numpy
// twin): identical lattice gradients on every driver, unlike sin-based hashes.

uint sdc_hash(uvec3 c, uint seed) {
    uint h = seed * 747796405u + 2891336453u;
    h ^= c.x * 1597334677u;
    h = (h ^ (h >> 16)) * 2246822519u;
    h ^= c.y * 3812015801u;
    h = (h ^ (h >> 13)) * 3266489917u;
    h ^= c.z * 2798796415u;
    h = (h ^ (h >> 16)) * 2246822519u;
    h ^= h >> 13;
    return h;
}

vec3 sdc_gradient(uint h) {
    uint k = h % 12u;
    float u = (k & 1u) == 0u ? 1.0 : -1.0;
    float v = (k & 2u) == 0u ? 1.0 : -1.0;
    uint pair = k >> 2;
    return pair == 0u ? vec3(u, v, 0.0) : (pair == 1u ? vec3(u, 0.0, v) : vec3(0.0, u, v));
}

float sdc_corner(uvec3 c, vec3 f, vec3 off, uint seed) {
    return dot(sdc_gradient(sdc_hash(c + uvec3(off), seed)), f - off);
}

float sdc_noise(vec3 p, uint seed) {
    vec3 i = floor(p);
    vec3 f = p - i;
    uvec3 c = uvec3(ivec3(i));
    vec3 w = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    float x00 = mix(sdc_corner(c, f, vec3(0.0, 0.0, 0.0), seed),
                    sdc_corner(c, f, vec3(1.0, 0.0, 0.0), seed), w.x);
    float x10 = mix(sdc_corner(c, f, vec3(0.0, 1.0, 0.0), seed),
                    sdc_corner(c, f, vec3(1.0, 1.0, 0.0), seed), w.x);
    float x01 = mix(sdc_corner(c, f, vec3(0.0, 0.0, 1.0), seed),
                    sdc_corner(c, f, vec3(1.0, 0.0, 1.0), seed), w.x);
    float x11 = mix(sdc_corner(c, f, vec3(0.0, 1.0, 1.0), seed),
                    sdc_corner(c, f, vec3(1.0, 1.0, 1.0), seed), w.x);
    return mix(mix(x00, x10, w.y), mix(x01, x11, w.y), w.z);
}

float sdc_fbm(vec3 p, float octaves, float lacunarity, float gain, float seed) {
    float total = 0.0;
    float amp = 1.0;
    uint s = uint(seed);
    for (int o = 0; o < 12; o++) {  // a fixed trip count, no break: unrolled
        if (float(o) < octaves) {
            total += amp * sdc_noise(p, s + uint(o));
            amp *= gain;
            p *= lacunarity;
        }
    }
    return total;
}

// Weight of a region-limited deformation: 1 inside a sphere (shape 0) or box
// (shape 1) about centre, fading to 0 over falloff; 1 everywhere for falloff 0.
float sdc_region(vec3 p, vec3 centre, float radius, vec3 size, float falloff, float shape) {
    if (falloff <= 0.0) return 1.0;
    vec3 q = p - centre;
    float d;
    if (shape < 0.5) {
        d = length(q) - radius;
    } else {
        vec3 e = abs(q) - size / 2.0;
        d = length(max(e, 0.0)) + min(max(e.x, max(e.y, e.z)), 0.0);
    }
    float t = clamp(d / falloff, 0.0, 1.0);
    return 1.0 - t * t * (3.0 - 2.0 * t);
}
