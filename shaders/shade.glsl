// Shading rules shared by both tracer structures (trace.frag, a loop per
// phase, and trace_compact.frag, one call site of the scene): the constants,
// the light terms, the curvature from the taps and the ramp of curvature
// shading.  sdfc/cpu/reference.py mirrors each of them.  The constants
// (SDC_TRACER_*, SDC_SHADING_*, SDC_SHADOW_*, SDC_AO_*, SDC_SPECULAR*,
// SDC_GAMMA, SDC_CURVATURE_*) are written before this file by
// sdfc/glsl/codegen.py from sdfc/core/shading.py and sdfc/frontend/settings.py.

vec3 sdc_light_dir(int k, vec3 pos) {
    vec4 l = sdc_light_pos[k];
    return l.w > 0.5 ? normalize(l.xyz - pos) : normalize(l.xyz);
}

float sdc_light_dist(int k, vec3 pos) {
    vec4 l = sdc_light_pos[k];
    return l.w > 0.5 ? length(l.xyz - pos) : sdc_max_distance;
}

vec3 sdc_light_term(int k, vec3 pos, vec3 nrm, vec3 rd, vec3 base, float shade) {
    vec3 l = sdc_light_dir(k, pos);
    float diffuse = max(dot(nrm, l), 0.0);
    vec3 hv = normalize(l - rd);
    float spec = SDC_SPECULAR * pow(max(dot(nrm, hv), 0.0), SDC_SPECULAR_EXPONENT);
    return (base * diffuse + spec) * sdc_light_color[k] * shade;
}

// The offset of normal tap k (0..5): +x, -x, +y, -y, +z, -z.
vec3 sdc_tap(int k) {
    vec3 axis = vec3(equal(ivec3(k >> 1), ivec3(0, 1, 2)));
    return (k & 1) == 0 ? axis : -axis;
}

// Mixed tap k (0..11) of the Hessian: the pair of axes k / 4 (xy, xz, yz) and
// the signs k % 4 (++, +-, -+, --) of the offsets along them.
vec3 sdc_mixed_tap(int k) {
    int m = k >> 2;
    int c = k & 3;
    vec3 a = m == 2 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 b = m == 0 ? vec3(0.0, 1.0, 0.0) : vec3(0.0, 0.0, 1.0);
    return (c < 2 ? a : -a) + ((c & 1) == 0 ? b : -b);
}

// v with x added to its component i (0..2): a select, not a dynamic index,
// and exact (no 0 * x that an infinite x would turn into NaN).
vec3 sdc_add_at(vec3 v, int i, float x) {
    return mix(v, v + x, equal(ivec3(i), ivec3(0, 1, 2)));
}

// Mean and Gaussian curvature from the taps: the sums grad = f(p + hs e_i) -
// f(p - hs e_i) and fsum = f(p + hs e_i) + f(p - hs e_i), the signed mixed
// sums (xy, xz, yz) and f0 = f(p).  Gradient and Hessian by central
// differences, then the course's K = g^T adj(Hf) g / |g|^4 and
// H = (|g|^2 tr(Hf) - g^T Hf g) / (2 |g|^3); (0, 0) where g = 0.
vec2 sdc_curvatures(vec3 grad, vec3 fsum, vec3 mixed, float f0, float hs) {
    vec3 g = grad / (2.0 * hs);
    vec3 d = (fsum - 2.0 * f0) / (hs * hs);
    vec3 m = mixed / (4.0 * hs * hs);
    float n2 = g.x * g.x + g.y * g.y + g.z * g.z;
    float ghg = g.x * g.x * d.x + g.y * g.y * d.y + g.z * g.z * d.z
                + 2.0 * (g.x * g.y * m.x + g.x * g.z * m.y + g.y * g.z * m.z);
    float axx = d.y * d.z - m.z * m.z;
    float ayy = d.x * d.z - m.y * m.y;
    float azz = d.x * d.y - m.x * m.x;
    float axy = m.y * m.z - m.x * d.z;
    float axz = m.x * m.z - m.y * d.y;
    float ayz = m.x * m.y - d.x * m.z;
    float gag = g.x * g.x * axx + g.y * g.y * ayy + g.z * g.z * azz
                + 2.0 * (g.x * g.y * axy + g.x * g.z * axz + g.y * g.z * ayz);
    if (n2 > 0.0) return vec2((n2 * (d.x + d.y + d.z) - ghg) / (2.0 * n2 * sqrt(n2)),
                              gag / (n2 * n2));
    return vec2(0.0);
}

// Curvature shading: the mean curvature H squashed to u = Hs / (1 + |Hs|) in
// (-1, 1) (s: sdc_curvature_scale) on a ramp from blue (concave) through a
// light grey (flat) to red (convex).
vec3 sdc_curvature_color(float hm) {
    float u = hm * sdc_curvature_scale;
    u = u / (1.0 + abs(u));
    return u >= 0.0 ? mix(SDC_CURVATURE_FLAT, SDC_CURVATURE_CONVEX, u)
                    : mix(SDC_CURVATURE_FLAT, SDC_CURVATURE_CONCAVE, -u);
}

// The ray through pixel centre `frag` (window coordinates, origin at the
// bottom left) moved by sdc_subpixel.
vec3 sdc_ray(vec2 frag) {
    vec2 uv = (2.0 * (frag + sdc_subpixel) - sdc_resolution) / sdc_resolution.y;
    return normalize(sdc_cam_forward + uv.x * sdc_cam_right + uv.y * sdc_cam_up);
}

// The pixel's colour: ambient (times occlusion) plus the lights, gamma-encoded,
// on a hit; the background gradient otherwise.
vec3 sdc_pixel(bool hit, vec3 rd, vec3 base, float ao, vec3 lit) {
    if (!hit) return mix(sdc_bg_bottom, sdc_bg_top, 0.5 + 0.5 * rd.y);
    return pow(clamp(base * sdc_ambient * ao + lit, 0.0, 1.0), vec3(1.0 / SDC_GAMMA));
}
