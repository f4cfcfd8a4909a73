// grid1000, by hand: 1,000 spheres and boxes over a ground plane, found
// through a uniform grid of 22^3 cells over [-2.72, 2.72]^3.
// Scene: grid_scene() of bench/bench_handwritten.py; iChannel0: its
// grid_channel() (float RGBA, read with texelFetch):
//   texel (x + 22 y, z): cell (x, y, z) -> (first texel x, row, entries, 0);
//   from that texel on, two texels per entry: (centre, kind: 0 sphere, 1 box)
//   and (radius or half size, palette index).
// Tracing and shading: sdfc's rules.

const float INV_L = 1.0;  // 1 / Lipschitz bound of map()

const vec3 EYE = vec3(0.0, 2.5, 7.5);
const vec3 TARGET = vec3(0.0, 0.0, 0.0);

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

// The tracer and shading: tracer.glsl, appended by the benchmark.
