// text (sdfc/core/ops/text.py): the signed distance to a font's glyph contours,
// quadratic Bezier segments and lines, in ems (the row scales by the size).
// The numbers come as one array (sdc_data, shaders/shapes2d.glsl), built by
// sdfc/core/outline_grid.py over a uniform grid of cells on the ink's padded box:
//
//   cell i (i = row * columns + column):  first + 2i      (ox, oy, winding at o,
//                                                          the crossing run's end)
//                                         first + 2i + 1  (its list's row, its lines'
//                                                          count, the list's length,
//                                                          the crossing run's start)
//   segment k:                            first + segs + 2k      (a.xy, c.xy)
//                                         first + segs + 2k + 1  (b.xy, 1 for a line, 0)
//   lists: four segment numbers a vec4: the lines that do not cross the cell, the
//          lines that do, the curves that do, the curves that do not.
//
// A cell's list holds every segment that can be nearest to a point of the cell,
// so the least distance over it is the distance.  The sign is the nonzero rule:
// the winding number at p is the one at the cell's reference point o (found on
// the CPU, o clear of every contour) plus the signed crossings of the segment
// o -> p, which stays in the cell, with the segments that cross the cell.

// The squared distance from x to the quadratic Bezier a, b, c: the closest
// point's parameter solves the cubic (B(t) - x) . B'(t) = 0, here
// t^3 + 3 kx t^2 + 3 ky t + kz = 0, by Cardano's formula (one real root) or
// the trigonometric one (three: the outer two are the minima), each root then
// polished by a Newton step (the formula loses digits for a nearly straight
// segment) and clamped to [0, 1]; the ends are candidates too.
float sdc_text_quad(vec2 x, vec2 a, vec2 b, vec2 c) {
    vec2 A = b - a;
    vec2 B = a - 2.0 * b + c;
    vec2 w = a - x;
    float kk = 1.0 / dot(B, B);
    float kx = kk * dot(A, B);
    float ky = kk * (2.0 * dot(A, A) + dot(w, B)) / 3.0;
    float kz = kk * dot(w, A);
    float P = ky - kx * kx;
    float Q = kx * (2.0 * kx * kx - 3.0 * ky) + kz;
    float h = Q * Q + 4.0 * P * P * P;
    vec2 t = vec2(0.0);
    if (h >= 0.0) {
        float s = sqrt(h);
        vec2 z = (vec2(s, -s) - Q) * 0.5;
        vec2 r = sign(z) * pow(abs(z), vec2(1.0 / 3.0));
        t = vec2(r.x + r.y - kx);
    } else {
        float m = sqrt(-P);
        float cv = clamp(Q / (2.0 * P * m), -1.0, 1.0);
        float v = atan(sqrt(1.0 - cv * cv), cv) / 3.0;
        float cs = cos(v);
        float sn = sin(v) * 1.7320508;
        t = vec2(2.0 * cs, -sn - cs) * m - kx;
    }
    float best = min(dot(w, w), dot(c - x, c - x));
    for (int i = 0; i < 2; i++) {
        float u = i == 0 ? t.x : t.y;
        vec2 d = A + u * B;
        vec2 e = w + u * (2.0 * A + u * B);
        float g = dot(e, d);
        float gp = 2.0 * dot(d, d) + dot(e, B);
        if (gp > 0.0) u -= g / gp;
        u = clamp(u, 0.0, 1.0);
        vec2 f = w + u * (2.0 * A + u * B);
        best = min(best, dot(f, f));
    }
    return best;
}

float sdc_text_line(vec2 x, vec2 a, vec2 c) {
    vec2 e = c - a;
    vec2 w = x - a;
    vec2 q = w - e * clamp(dot(w, e) / dot(e, e), 0.0, 1.0);
    return dot(q, q);
}

// The change of the winding number from o to x across the segment a, b, c (a
// line if `line`): with n normal to x - o, the segment's height over the line
// through o and x is h(t) = h0 + 2 be t + al t^2, and the segment's side
// (above, or not) changes at its roots.  The sides at the ends come from the
// ends themselves, the same numbers for two segments that meet, so a contour
// crossing the line at a vertex counts once and one touching it not at all.
// Each change at a point between o and x counts: from above to not above +1
// (the contour runs from the left of o -> x to its right), the other way -1.
float sdc_text_crossing(vec2 o, vec2 x, vec2 a, vec2 b, vec2 c, float line) {
    vec2 d = x - o;
    vec2 n = vec2(-d.y, d.x);
    float h0 = dot(a - o, n);
    float h1 = dot(c - o, n);
    float al = line > 0.5 ? 0.0 : h0 - 2.0 * dot(b - o, n) + h1;
    float be = line > 0.5 ? (h1 - h0) * 0.5 : dot(b - o, n) - h0;
    bool s0 = h0 > 0.0;
    bool s1 = h1 > 0.0;
    float disc = max(be * be - al * h0, 0.0);
    float q = -(be + (be >= 0.0 ? 1.0 : -1.0) * sqrt(disc));
    float r1 = al != 0.0 ? q / al : 1e30;
    float r2 = q != 0.0 ? h0 / q : 1e30;
    float first = s0 ? 1.0 : -1.0;
    vec2 ts = vec2(-1.0);
    vec2 signs = vec2(0.0);
    if (s0 != s1) {
        float d1 = max(max(-r1, r1 - 1.0), 0.0);
        float d2 = max(max(-r2, r2 - 1.0), 0.0);
        ts = vec2(clamp(d1 <= d2 ? r1 : r2, 0.0, 1.0), -1.0);
        signs = vec2(first, 0.0);
    } else if (al != 0.0) {
        float te = -be / al;
        float he = h0 - be * be / al;
        if (te > 0.0 && te < 1.0 && (he > 0.0) != s0) {
            ts = vec2(min(r1, r2), max(r1, r2));
            signs = vec2(first, -first);
        }
    }
    float dd = dot(d, d);
    float total = 0.0;
    for (int i = 0; i < 2; i++) {
        float t = i == 0 ? ts.x : ts.y;
        float sg = i == 0 ? signs.x : signs.y;
        vec2 pt = a + t * (2.0 * (b - a) + t * (a - 2.0 * b + c));
        float u = dot(pt - o, d);
        if (sg != 0.0 && u >= 0.0 && u <= dd) total += sg;
    }
    return total;
}

// The number of the k-th segment of the list from row `list` of `n` (k is
// kept in the list: the numpy translation runs a loop's masked iterations).
float sdc_text_item(float list, float k, float n) {
    float r = floor(clamp(k, 0.0, max(n - 1.0, 0.0)) / 4.0);
    vec4 ids = sdc_data(list + r);
    float j = clamp(k, 0.0, max(n - 1.0, 0.0)) - 4.0 * r;
    return j < 0.5 ? ids.x : (j < 1.5 ? ids.y : (j < 2.5 ? ids.z : ids.w));
}

// box: the grid's (lo.x, lo.y, hi.x, hi.y); cells: its columns and rows; cell:
// a cell's side; segs: the row of segment 0 from `first`; size: the em in scene
// units.  Beyond the box, with q the nearest point of the box (outside every
// contour), sqrt(|x - q|^2 + d(q)^2): a lower bound of the distance (the box is
// convex and holds the contours), equal to it on the box.
float sdc_text(vec3 p, float first, vec4 box, vec2 cells, float cell, float segs,
               float size) {
    vec2 x = p.xy / size;
    vec2 q = clamp(x, box.xy, box.zw);
    vec2 ij = clamp(floor((q - box.xy) / cell), vec2(0.0), cells - 1.0);
    float at = first + 2.0 * (ij.y * cells.x + ij.x);
    vec4 ref = sdc_data(at);
    vec4 info = sdc_data(at + 1.0);
    float list = first + info.x;
    float seg0 = first + segs;
    float wind = ref.z;
    for (int k = 0; k < 4096; k++) {
        float i = info.w + float(k);
        if (i >= ref.w) break;
        float s = seg0 + 2.0 * sdc_text_item(list, i, ref.w);
        vec4 ac = sdc_data(s);
        vec4 bl = sdc_data(s + 1.0);
        wind += sdc_text_crossing(ref.xy, q, ac.xy, bl.xy, ac.zw, bl.z);
    }
    float best = 1e30;
    for (int k = 0; k < 4096; k++) {
        if (float(k) >= info.y) break;
        vec4 ac = sdc_data(seg0 + 2.0 * sdc_text_item(list, float(k), info.y));
        best = min(best, sdc_text_line(q, ac.xy, ac.zw));
    }
    for (int k = 0; k < 4096; k++) {
        float i = info.y + float(k);
        if (i >= info.z) break;
        float s = seg0 + 2.0 * sdc_text_item(list, i, info.z);
        vec4 ac = sdc_data(s);
        vec4 bl = sdc_data(s + 1.0);
        best = min(best, sdc_text_quad(q, ac.xy, bl.xy, ac.zw));
    }
    // In scene units from here: x - q squared may overflow for a tiny size.
    float d = sqrt(best) * (abs(wind) > 0.5 ? -1.0 : 1.0) * size;
    vec2 e = p.xy - q * size;
    float e2 = dot(e, e);
    if (x.x != q.x || x.y != q.y) d = sqrt(e2 + d * d);
    return d;
}
