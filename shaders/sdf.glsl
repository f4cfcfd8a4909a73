// sdfc distance helpers: one per row of the operation table (sdfc/core/ops.py).
// A primitive returns a float distance; a distance value elsewhere is a vec4
// (distance, r, g, b) whose colour is -1 until a node paints it.

vec4 sdc_leaf(float d) { return vec4(d, -1.0, -1.0, -1.0); }

float sdc_sphere(vec3 p, float radius) { return length(p) - radius; }

float sdc_box(vec3 p, vec3 half_size) {
    vec3 q = abs(p) - half_size;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0));
}

float sdc_rounded_box(vec3 p, vec3 half_size, float radius) {
    vec3 q = abs(p) - half_size + radius;
    return min(max(q.x, max(q.y, q.z)), 0.0) + length(max(q, 0.0)) - radius;
}

float sdc_torus(vec3 p, float major_radius, float minor_radius) {
    vec2 q = vec2(length(p.xz) - major_radius, p.y);
    return length(q) - minor_radius;
}

float sdc_capsule(vec3 p, vec3 a, vec3 b, float radius) {
    vec3 pa = p - a;
    vec3 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-20), 0.0, 1.0);
    return length(pa - ba * h) - radius;
}

float sdc_cylinder(vec3 p, float radius, float half_height) {
    vec2 d = abs(vec2(length(p.xz), p.y)) - vec2(radius, half_height);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

float sdc_plane(vec3 p, vec3 normal, float offset) { return dot(p, normal) - offset; }

float sdc_disc(vec3 p, float radius, float half_thickness) {
    vec2 q = vec2(max(length(p.xz) - radius, 0.0), p.y);
    return length(q) - half_thickness;
}

float sdc_ellipsoid(vec3 p, vec3 radii, float min_radius) {
    return (length(p / radii) - 1.0) * min_radius;
}

float sdc_capped_cone(vec3 p, float half_height, float r1, float r2) {
    vec2 q = vec2(length(p.xz), p.y);
    vec2 k1 = vec2(r2, half_height);
    vec2 k2 = vec2(r2 - r1, 2.0 * half_height);
    vec2 ca = vec2(q.x - min(q.x, q.y < 0.0 ? r1 : r2), abs(q.y) - half_height);
    vec2 cb = q - k1 + k2 * clamp(dot(k1 - q, k2) / dot(k2, k2), 0.0, 1.0);
    float s = (cb.x < 0.0 && ca.y < 0.0) ? -1.0 : 1.0;
    return s * sqrt(min(dot(ca, ca), dot(cb, cb)));
}

float sdc_round_cone(vec3 p, vec3 a, vec3 b, float ra, float rb) {
    vec3 ba = b - a;
    float l2 = dot(ba, ba);
    float rr = ra - rb;
    float a2 = l2 - rr * rr;
    float il2 = 1.0 / l2;
    vec3 pa = p - a;
    float y = dot(pa, ba);
    float z = y - l2;
    vec3 xv = pa * l2 - ba * y;
    float x2 = dot(xv, xv);
    float y2 = y * y * l2;
    float z2 = z * z * l2;
    float k = sign(rr) * rr * rr * x2;
    if (sign(z) * a2 * z2 > k) return sqrt(x2 + z2) * il2 - rb;
    if (sign(y) * a2 * y2 < k) return sqrt(x2 + y2) * il2 - ra;
    return (sqrt(x2 * a2 * il2) + y * rr) * il2 - ra;
}

float sdc_octahedron(vec3 p, float s) {
    p = abs(p);
    float m = p.x + p.y + p.z - s;
    vec3 q;
    if (3.0 * p.x < m) q = p;
    else if (3.0 * p.y < m) q = p.yzx;
    else if (3.0 * p.z < m) q = p.zxy;
    else return m * 0.57735027;
    float k = clamp(0.5 * (q.z - q.y + s), 0.0, s);
    return length(vec3(q.x, q.y - s + k, q.z - k));
}

float sdc_hex_prism(vec3 p, float apothem, float half_height) {
    const vec3 k = vec3(-0.8660254, 0.5, 0.57735);
    vec3 q = abs(p.xzy);
    vec2 xy = q.xy;
    xy -= 2.0 * min(dot(k.xy, xy), 0.0) * k.xy;
    float dx = length(xy - vec2(clamp(xy.x, -k.z * apothem, k.z * apothem), apothem))
               * sign(xy.y - apothem);
    vec2 d = vec2(dx, q.z - half_height);
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

float sdc_dot2(vec3 v) { return dot(v, v); }

float sdc_edge(vec3 e, vec3 pe) {
    return sdc_dot2(e * clamp(dot(e, pe) / dot(e, e), 0.0, 1.0) - pe);
}

float sdc_triangle(vec3 p, vec3 a, vec3 b, vec3 c, float half_thickness) {
    vec3 ba = b - a; vec3 pa = p - a;
    vec3 cb = c - b; vec3 pb = p - b;
    vec3 ac = a - c; vec3 pc = p - c;
    vec3 nor = cross(ba, ac);
    bool outside = sign(dot(cross(ba, nor), pa)) + sign(dot(cross(cb, nor), pb))
                   + sign(dot(cross(ac, nor), pc)) < 2.0;
    float d2 = outside ? min(min(sdc_edge(ba, pa), sdc_edge(cb, pb)), sdc_edge(ac, pc))
                       : dot(nor, pa) * dot(nor, pa) / sdc_dot2(nor);
    return sqrt(d2) - half_thickness;
}

float sdc_quad(vec3 p, vec3 a, vec3 b, vec3 c, vec3 d, float half_thickness) {
    vec3 ba = b - a; vec3 pa = p - a;
    vec3 cb = c - b; vec3 pb = p - b;
    vec3 dc = d - c; vec3 pc = p - c;
    vec3 ad = a - d; vec3 pd = p - d;
    vec3 nor = cross(ba, ad);
    bool outside = sign(dot(cross(ba, nor), pa)) + sign(dot(cross(cb, nor), pb))
                   + sign(dot(cross(dc, nor), pc)) + sign(dot(cross(ad, nor), pd)) < 3.0;
    float d2 = outside ? min(min(sdc_edge(ba, pa), sdc_edge(cb, pb)),
                             min(sdc_edge(dc, pc), sdc_edge(ad, pd)))
                       : dot(nor, pa) * dot(nor, pa) / sdc_dot2(nor);
    return sqrt(d2) - half_thickness;
}

// Distance values are vec4 (distance, colour; colour -1 where no node
// paints); each operation on them also has a float overload on the distance
// alone, which the distance-only variant of the scene (sdc_dist) calls.  The
// vec4 form computes its distance by the float one, so the two agree (the
// hard CSG picks by comparison, which min and max match for numbers).

float sdc_union(float a, float b) { return min(a, b); }

vec4 sdc_union(vec4 a, vec4 b) { return a.x < b.x ? a : b; }

float sdc_intersection(float a, float b) { return max(a, b); }

vec4 sdc_intersection(vec4 a, vec4 b) { return a.x > b.x ? a : b; }

float sdc_difference(float a, float b) { return max(a, -b); }

vec4 sdc_difference(vec4 a, vec4 b) {
    vec4 nb = vec4(-b.x, b.yzw);
    return nb.x > a.x ? nb : a;
}

// Smooth blends: the course's correction g = r h^3 / 6 (kernel 0) or r h^2 / 4
// (kernel 1), h = max(r - |a - b|, 0) / r.
float sdc_correction(float a, float b, float radius, float kernel) {
    float h = max(radius - abs(a - b), 0.0) / radius;
    return kernel < 0.5 ? radius * h * h * h / 6.0 : radius * h * h / 4.0;
}

vec3 sdc_blend_color(vec4 a, vec4 b, float w) {
    if (a.y >= 0.0 && b.y >= 0.0) return b.yzw * (1.0 - w) + a.yzw * w;
    return w >= 0.5 ? a.yzw : b.yzw;
}

float sdc_smooth_union(float a, float b, float radius, float kernel) {
    return min(a, b) - sdc_correction(a, b, radius, kernel);
}

vec4 sdc_smooth_union(vec4 a, vec4 b, float radius, float kernel) {
    float d = sdc_smooth_union(a.x, b.x, radius, kernel);
    float w = clamp(0.5 + 0.5 * (b.x - a.x) / radius, 0.0, 1.0);
    return vec4(d, sdc_blend_color(a, b, w));
}

float sdc_smooth_intersection(float a, float b, float radius, float kernel) {
    return max(a, b) + sdc_correction(a, b, radius, kernel);
}

vec4 sdc_smooth_intersection(vec4 a, vec4 b, float radius, float kernel) {
    float d = sdc_smooth_intersection(a.x, b.x, radius, kernel);
    float w = clamp(0.5 + 0.5 * (a.x - b.x) / radius, 0.0, 1.0);
    return vec4(d, sdc_blend_color(a, b, w));
}

float sdc_smooth_difference(float a, float b, float radius, float kernel) {
    return sdc_smooth_intersection(a, -b, radius, kernel);
}

vec4 sdc_smooth_difference(vec4 a, vec4 b, float radius, float kernel) {
    return sdc_smooth_intersection(a, vec4(-b.x, b.yzw), radius, kernel);
}

float sdc_morph(float a, float b, float t) { return a * (1.0 - t) + b * t; }

vec4 sdc_morph(vec4 a, vec4 b, float t) {
    return vec4(sdc_morph(a.x, b.x, t), sdc_blend_color(a, b, 1.0 - t));
}

// Modifiers: one child's distance reshaped (d, the point p, numbers).
float sdc_offset(float d, vec3 p, float radius) { return d - radius; }

vec4 sdc_offset(vec4 d, vec3 p, float radius) { return vec4(sdc_offset(d.x, p, radius), d.yzw); }

float sdc_shell(float d, vec3 p, float half_thickness) { return abs(d) - half_thickness; }

vec4 sdc_shell(vec4 d, vec3 p, float half_thickness) {
    return vec4(sdc_shell(d.x, p, half_thickness), d.yzw);
}

// The displacement by fBm everywhere (the lean form lower picks for no region:
// the region's code stays out of every inlined copy of the scene).
float sdc_displace_everywhere(float d, vec3 p, float amplitude, float frequency, float octaves,
                              float lacunarity, float gain, float seed) {
    return d + amplitude * sdc_fbm(p * frequency, octaves, lacunarity, gain, seed);
}

vec4 sdc_displace_everywhere(vec4 d, vec3 p, float amplitude, float frequency, float octaves,
                             float lacunarity, float gain, float seed) {
    return vec4(sdc_displace_everywhere(d.x, p, amplitude, frequency, octaves, lacunarity, gain,
                                        seed), d.yzw);
}

float sdc_displace(float d, vec3 p, float amplitude, float frequency, float octaves,
                   float lacunarity, float gain, float seed, vec3 centre, float radius,
                   vec3 size, float falloff, float shape) {
    float m = sdc_region(p, centre, radius, size, falloff, shape);
    return sdc_displace_everywhere(d, p, amplitude * m, frequency, octaves, lacunarity, gain,
                                   seed);
}

vec4 sdc_displace(vec4 d, vec3 p, float amplitude, float frequency, float octaves,
                  float lacunarity, float gain, float seed, vec3 centre, float radius,
                  vec3 size, float falloff, float shape) {
    return vec4(sdc_displace(d.x, p, amplitude, frequency, octaves, lacunarity, gain, seed,
                             centre, radius, size, falloff, shape), d.yzw);
}

// Warps: the point handed to the child.
vec3 sdc_symmetry(vec3 p, vec3 mask) { return p * (1.0 - mask) + abs(p) * mask; }

vec3 sdc_mirror(vec3 p, vec3 normal, float offset) {
    float k = max(dot(p, normal) - offset, 0.0);
    return p - (2.0 * k) * normal;
}

vec3 sdc_cells(vec3 p, vec3 period, vec3 count) {
    vec3 safe = mix(vec3(1.0), period, step(1e-30, period));
    vec3 k = floor(p / safe + 0.5);
    k = mix(k, clamp(k, -count, count), step(0.0, count));
    return mix(vec3(0.0), k, step(1e-30, period));
}

vec3 sdc_repeat(vec3 p, vec3 period, vec3 count, float margin) {
    return p - period * sdc_cells(p, period, count);
}

float sdc_repeat_bound(vec3 p, vec3 period, vec3 count, float margin) {
    vec3 k = sdc_cells(p, period, count);
    vec3 q = p - period * k;
    float best = 1e30;
    for (int i = 0; i < 3; i++) {
        if (period[i] > 0.0) {
            if (count[i] < 0.0 || k[i] < count[i]) best = min(best, period[i] / 2.0 - q[i]);
            if (count[i] < 0.0 || k[i] > -count[i]) best = min(best, period[i] / 2.0 + q[i]);
        }
    }
    return best + margin;
}

vec3 sdc_sector(vec3 p, float count) {
    float s = 6.2831855 / count;
    float k = floor(atan(p.z, p.x) / s + 0.5);
    float c = cos(k * s);
    float sn = sin(k * s);
    return vec3(c * p.x + sn * p.z, p.y, -sn * p.x + c * p.z);
}

vec3 sdc_circular(vec3 p, float count, float margin) { return sdc_sector(p, count); }

float sdc_circular_bound(vec3 p, float count, float margin) {
    vec3 q = sdc_sector(p, count);
    float h = 6.2831855 / count / 2.0;
    return min(sin(h) * q.x - cos(h) * q.z, sin(h) * q.x + cos(h) * q.z) + margin;
}

vec3 sdc_elongate(vec3 p, vec3 half_size) { return p - clamp(p, -half_size, half_size); }

// Deformations: the point projected onto a region that holds the shape, then
// deformed; the *_outside helpers give the signed distance to that region.
vec3 sdc_radial_clamp3(vec3 v, float r) {
    float n = length(v);
    return n > r ? v * (r / max(n, 1e-30)) : v;
}

vec2 sdc_radial_clamp2(vec2 v, float r) {
    float n = length(v);
    return n > r ? v * (r / max(n, 1e-30)) : v;
}

vec3 sdc_twist(vec3 p, vec3 axis, float rate, float radius) {
    float h = dot(p, axis);
    vec3 q = sdc_radial_clamp3(p - h * axis, radius) + h * axis;
    float ang = -rate * h;
    float c = cos(ang);
    float s = sin(ang);
    return q * c + cross(axis, q) * s + axis * (h * (1.0 - c));
}

// sdc_twist about a coordinate axis, p's components given in the order (that
// axis, the next, the one after): the form of a twist about x, y or z with its
// numbers baked in (sdfc/glsl/literal_forms.py).  The same values but along
// the axis, which sdc_twist computes as h c + h (1 - c) and this keeps as h.
vec3 sdc_twist_axial(vec3 p, float rate, float radius) {
    vec2 q = sdc_radial_clamp2(p.yz, radius);
    float ang = -rate * p.x;
    float c = cos(ang);
    float s = sin(ang);
    return vec3(p.x, q.x * c - q.y * s, q.y * c + q.x * s);
}

float sdc_twist_outside(vec3 p, vec3 axis, float rate, float radius) {
    float h = dot(p, axis);
    return length(p - h * axis) - radius;
}

// Signed distance to the capped cylinder that holds a bent or tapered shape
// (negative inside it, so the max with the child keeps the child's inside).
float sdc_cylinder_outside(vec2 across, float along, float radius, float lo, float hi) {
    vec2 d = vec2(length(across) - radius, max(lo - along, along - hi));
    return min(max(d.x, d.y), 0.0) + length(max(d, 0.0));
}

vec3 sdc_bend(vec3 p, float rate, float radius, float lo, float hi) {
    vec3 q = vec3(sdc_radial_clamp2(p.xy, radius), clamp(p.z, lo, hi));
    float c = cos(rate * q.x);
    float s = sin(rate * q.x);
    return vec3(c * q.x - s * q.y, s * q.x + c * q.y, q.z);
}

float sdc_bend_outside(vec3 p, float rate, float radius, float lo, float hi) {
    return sdc_cylinder_outside(p.xy, p.z, radius, lo, hi);
}

vec3 sdc_taper(vec3 p, float rate, float radius, float lo, float hi) {
    vec2 xz = sdc_radial_clamp2(p.xz, radius);
    float y = clamp(p.y, lo, hi);
    float s = 1.0 + rate * y;
    return vec3(xz.x / s, y, xz.y / s);
}

float sdc_taper_outside(vec3 p, float rate, float radius, float lo, float hi) {
    return sdc_cylinder_outside(p.xz, p.y, radius, lo, hi);
}

// The noise warp everywhere (the lean form for no region).
vec3 sdc_warp_noise_everywhere(vec3 p, float amplitude, float frequency, float octaves,
                               float lacunarity, float gain, float seed) {
    vec3 delta = sdc_fbm3(p * frequency, octaves, lacunarity, gain,
                          seed + vec3(0.0, 1013.0, 2027.0));
    return p - amplitude * delta;
}

vec3 sdc_warp_noise(vec3 p, float amplitude, float frequency, float octaves, float lacunarity,
                    float gain, float seed, vec3 centre, float radius, vec3 size,
                    float falloff, float shape) {
    float m = sdc_region(p, centre, radius, size, falloff, shape);
    return sdc_warp_noise_everywhere(p, amplitude * m, frequency, octaves, lacunarity, gain,
                                     seed);
}

// Blobs: a field value is vec2(g, distance to the blob's support), summed by blend.
float sdc_falloff(float r2, float radius, float strength) {
    float t = max(1.0 - r2 / (radius * radius), 0.0);
    return strength * t * t * t;
}

vec2 sdc_field(float r2, float radius, float strength) {
    return vec2(sdc_falloff(r2, radius, strength), sqrt(r2) - radius);
}

vec2 sdc_blob(vec3 p, vec3 centre, float radius, float strength) {
    vec3 d = p - centre;
    return sdc_field(dot(d, d), radius, strength);
}

vec2 sdc_blob_segment(vec3 p, vec3 a, vec3 b, float radius, float strength) {
    vec3 pa = p - a;
    vec3 ba = b - a;
    float h = clamp(dot(pa, ba) / max(dot(ba, ba), 1e-20), 0.0, 1.0);
    vec3 d = pa - ba * h;
    return sdc_field(dot(d, d), radius, strength);
}

vec2 sdc_field_add(vec2 a, vec2 b) { return vec2(a.x + b.x, min(a.y, b.y)); }

float sdc_blend(vec2 total, float threshold, float inv_lipschitz, float far_field) {
    return (threshold - total.x) * inv_lipschitz + far_field * max(total.y, 0.0);
}

// Lowered forms (sdfc/compiler/lower.py): fused transforms, distance scaling, colour.
vec3 sdc_affine(vec3 p, vec4 r0, vec4 r1, vec4 r2) {
    vec4 h = vec4(p, 1.0);
    return vec3(dot(r0, h), dot(r1, h), dot(r2, h));
}

float sdc_scale_dist(float d, float factor) { return d * factor; }

vec4 sdc_scale_dist(vec4 d, float factor) { return vec4(sdc_scale_dist(d.x, factor), d.yzw); }

float sdc_paint(float d, vec3 color) { return d; }

vec4 sdc_paint(vec4 d, vec3 color) { return d.y < 0.0 ? vec4(d.x, color) : d; }

float sdc_max_dist(float d, float x) { return max(d, x); }

vec4 sdc_max_dist(vec4 d, float x) { return vec4(sdc_max_dist(d.x, x), d.yzw); }

float sdc_min_dist(float d, float x) { return min(d, x); }

vec4 sdc_min_dist(vec4 d, float x) { return vec4(sdc_min_dist(d.x, x), d.yzw); }
