// Local Lipschitz bounds along a segment a + u d, 0 <= u <= len, for segment
// tracing (Galin et al. 2020).  Each bounds |d . grad f| over the segment; d
// is the ray direction carried through the scene's transforms (so not always
// of unit length).  sdfc/compiler/segment.py composes them into sdc_bound().

// d with components too small to divide by replaced by 1e-12 (their sign lost:
// a segment that parallel to a slab is treated as crossing it far away).
vec3 sdc_nonzero(vec3 d) {
    return vec3(abs(d.x) < 1e-12 ? 1e-12 : d.x, abs(d.y) < 1e-12 ? 1e-12 : d.y,
                abs(d.z) < 1e-12 ? 1e-12 : d.z);
}

// The part [near, far] of a + u d, 0 <= u <= len, inside the box [lo, hi]
// (near > far when it misses the box).
vec2 sdc_box_span(vec3 a, vec3 d, float len, vec3 lo, vec3 hi) {
    vec3 inv = 1.0 / sdc_nonzero(d);
    vec3 ta = (lo - a) * inv;
    vec3 tb = (hi - a) * inv;
    vec3 tn = min(ta, tb);
    vec3 tf = max(ta, tb);
    return vec2(max(0.0, max(tn.x, max(tn.y, tn.z))), min(len, min(tf.x, min(tf.y, tf.z))));
}

// A subtree with no local rule: its global bound L times |d|.
float sdc_seg_const(vec3 d, float lipschitz) { return lipschitz * length(d); }

// A modifier adds its own slope to its child's.
float sdc_seg_add(float k, vec3 d, float extra) { return k + extra * length(d); }

float sdc_seg_scale(float k, float factor) { return k * factor; }

// A transform's direction: the linear part of sdc_affine.
vec3 sdc_seg_linear(vec3 d, vec4 r0, vec4 r1, vec4 r2) {
    return vec3(dot(r0.xyz, d), dot(r1.xyz, d), dot(r2.xyz, d));
}

// A plane's slope along d is |n . d| everywhere.
float sdc_seg_plane(vec3 a, vec3 d, float len, vec3 normal, float offset) {
    return abs(dot(normal, d));
}

// Along a line, |p| - r is convex in u: its slope is largest in magnitude at
// an end of the segment.
float sdc_seg_sphere(vec3 a, vec3 d, float len, float radius) {
    vec3 b = a + d * len;
    float ka = dot(a, a) > 0.0 ? abs(dot(a, d)) / length(a) : length(d);
    float kb = dot(b, b) > 0.0 ? abs(dot(b, d)) / length(b) : length(d);
    return max(ka, kb);
}

// Blob fields: their slope bound where the segment meets the support (else
// 0), and how far along the segment it surely stays inside the support: where
// it leaves a ball around a that the support holds (0 when a is outside).
// 1.7173003 is the largest slope of the falloff (1 - r^2)^3, 96 / (25 sqrt 5),
// rounded up.
float sdc_seg_exit(vec3 a, vec3 d, vec3 centre, float reach) {
    vec3 ca = centre - a;
    float dd = max(dot(d, d), 1e-30);
    float b = dot(ca, d);
    float c = dot(ca, ca) - reach * reach;
    return c < 0.0 ? (b + sqrt(max(b * b - dd * c, 0.0))) / dd : 0.0;
}

float sdc_seg_touch(vec3 a, vec3 d, float len, vec3 centre, float reach, float slope) {
    vec3 ca = centre - a;
    float u = clamp(dot(ca, d) / max(dot(d, d), 1e-30), 0.0, len);
    vec3 gap = a + d * u - centre;
    return dot(gap, gap) < reach * reach ? slope * length(d) : 0.0;
}

// A point field's slope along the segment: with h the line's distance from
// the centre and s the signed distance along the line from its point nearest
// the centre, r^2 = s^2 + h^2 and d/ds g = -6 strength s / R^2 (1 - r^2 / R^2)^2,
// which in |s| rises to its peak at sqrt((R^2 - h^2) / 5) and falls to 0 where
// the line leaves the support: its largest value over the part of the
// segment inside the support is at the |s| there nearest the peak (0 when
// the segment misses the support).  sdc_seg_blob_slope is that slope alone.
float sdc_seg_blob_slope(vec3 a, vec3 d, float len, vec3 centre, float radius,
                         float strength) {
    float dd = max(dot(d, d), 1e-30);
    float dl = sqrt(dd);
    float l = dot(centre - a, d) / dd;
    vec3 gap = a + d * l - centre;
    float chord = radius * radius - dot(gap, gap);
    float reach = sqrt(max(chord, 0.0));
    float s0 = max(-l * dl, -reach);
    float s1 = min((len - l) * dl, reach);
    float near = s0 > 0.0 ? s0 : (s1 < 0.0 ? -s1 : 0.0);
    float s = clamp(0.4472136 * reach, near, max(-s0, s1));
    float w = (chord - s * s) / (radius * radius);
    float slope = chord > 0.0 && s0 <= s1 ? 6.0 * strength * s / (radius * radius) * w * w : 0.0;
    return slope * dl;
}

vec2 sdc_seg_blob(vec3 a, vec3 d, float len, vec3 centre, float radius, float strength) {
    return vec2(sdc_seg_blob_slope(a, d, len, centre, radius, strength),
                sdc_seg_exit(a, d, centre, radius));
}

// The support of a segment skeleton lies within the ball around its midpoint
// and holds the ball of radius R around the skeleton point nearest to a.
vec2 sdc_seg_blob_segment(vec3 a, vec3 d, float len, vec3 p0, vec3 p1, float radius,
                          float strength) {
    vec3 ba = p1 - p0;
    float h = clamp(dot(a - p0, ba) / max(dot(ba, ba), 1e-20), 0.0, 1.0);
    float reach = radius + 0.5 * length(ba);
    return vec2(sdc_seg_touch(a, d, len, 0.5 * (p0 + p1), reach,
                              1.7173003 * strength / radius),
                sdc_seg_exit(a, d, p0 + ba * h, radius));
}

// Fields' local bounds add up; the stretch surely inside the supports is the
// longest of theirs.
vec2 sdc_seg_field_add(vec2 a, vec2 b) { return vec2(a.x + b.x, max(a.y, b.y)); }

// The blend (T - sum g) / sum L + w max(support distance, 0): inside the
// supports only the first term varies, by at most the summed slopes of the
// fields the segment meets; outside them only the second, by w |d|, which counts
// unless the segment surely stays inside the supports.
float sdc_seg_blend(vec2 total, vec3 d, float len, float threshold, float inv_lipschitz,
                    float far_field) {
    float k = total.x * inv_lipschitz;
    return len > total.y ? max(k, far_field * length(d)) : k;
}
