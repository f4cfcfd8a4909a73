// mesh_file: a triangle mesh's distance sampled on a grid (sdfc/core/meshes.py)
// and read back by trilinear interpolation.  The samples lie at lo + h (i, j, k),
// 0 <= i <= cells.x (and so on), four to a vec4 along x: sample (i, j, k) is
// component i % 4 of the vec4 at first + (k (cells.y + 1) + j) row + i / 4, row
// the vec4s of one line of x.  Filtering is written out (8 reads of sdc_data),
// not left to a texture unit, so that the numpy translation, the table texture
// and the constants of a Shadertoy export give the same numbers.

// One line of x between the samples s and s + 1 of vec4 k (s = 4 k + lane):
// `weights` holds the lanes' weights within vec4 k, `tail` the weight of lane 0
// of vec4 k + 1 (the next sample when s is lane 3); that read is clamped to the
// line's last vec4, which is in the line whenever its weight is not 0.
float sdc_mesh_line(float base, float k, vec4 weights, float tail, float last) {
    vec4 a = sdc_data(base + k);
    vec4 b = sdc_data(base + min(k + 1.0, last));
    return dot(a, weights) + tail * b.x;
}

// The interpolated samples at q, in grid units within [0, cells].
float sdc_mesh_grid(vec3 q, float first, vec3 cells, float row) {
    vec3 c = min(floor(q), cells - 1.0);
    vec3 t = q - c;
    float k = floor(c.x * 0.25);
    float s = c.x - 4.0 * k;
    vec4 lane = vec4(0.0, 1.0, 2.0, 3.0);
    vec4 weights = (1.0 - t.x) * step(abs(lane - s), vec4(0.5))
                   + t.x * step(abs(lane - s - 1.0), vec4(0.5));
    float tail = t.x * step(2.5, s);
    float last = row - 1.0;
    float plane = (cells.y + 1.0) * row;
    float base = first + c.z * plane + c.y * row;
    float v00 = sdc_mesh_line(base, k, weights, tail, last);
    float v10 = sdc_mesh_line(base + row, k, weights, tail, last);
    float v01 = sdc_mesh_line(base + plane, k, weights, tail, last);
    float v11 = sdc_mesh_line(base + plane + row, k, weights, tail, last);
    return mix(mix(v00, v10, t.y), mix(v01, v11, t.y), t.z);
}

// The field: inside the grid's box the interpolated samples; outside it, with q
// the nearest point of the box, sqrt(|p - q|^2 + d(q)^2).  The mesh lies in the
// box, which is convex, so the angle at q between p and any point of the mesh is
// not acute: a lower bound of the distance (for d(q) exact).  The box is padded
// so that d(q) > 0 on its faces, where the two agree.  Less `thickness`: a shell
// around an unsigned distance (0 for a closed mesh's signed distance).  Slopes:
// sqrt(3) inside, sqrt(2) outside (sdfc/core/ops/meshfile.py).
float sdc_mesh_file(vec3 p, float first, vec3 lo, vec3 cells, float inv_step, float row,
                    float thickness) {
    vec3 g = (p - lo) * inv_step;
    vec3 q = clamp(g, vec3(0.0), cells);
    float d = sdc_mesh_grid(q, first, cells, row);
    vec3 r = (g - q) / inv_step;
    float away = dot(r, r);
    return (away > 0.0 ? sqrt(away + d * d) : d) - thickness;
}
