// sdfc distance helpers: one per row of the operation table (sdfc/ops.py).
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

vec4 sdc_union(vec4 a, vec4 b) { return a.x < b.x ? a : b; }

vec4 sdc_intersection(vec4 a, vec4 b) { return a.x > b.x ? a : b; }

vec4 sdc_difference(vec4 a, vec4 b) {
    vec4 nb = vec4(-b.x, b.yzw);
    return nb.x > a.x ? nb : a;
}

// Lowered forms (sdfc/lower.py): fused transforms, distance scaling, colour.
vec3 sdc_affine(vec3 p, vec4 r0, vec4 r1, vec4 r2) {
    vec4 h = vec4(p, 1.0);
    return vec3(dot(r0, h), dot(r1, h), dot(r2, h));
}

vec4 sdc_scale_dist(vec4 d, float factor) { return vec4(d.x * factor, d.yzw); }

vec4 sdc_paint(vec4 d, vec3 color) { return d.y < 0.0 ? vec4(d.x, color) : d; }
