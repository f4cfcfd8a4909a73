// twisted_column, by hand: a twisted pair of rounded bars between two slabs.
// Scene: scenes/twisted_column.json.  Tracing and shading: sdfc's rules.

// 1 / Lipschitz bound of the twist, k r / 2 + sqrt(1 + (k r / 2)^2) with
// k = 90 degrees (pi / 2 rad) per unit and r = 0.55 (the column's radius
// about the axis).
const float INV_L = 0.65734144;

const vec3 EYE = vec3(2.6, 1.2, 3.4);
const vec3 TARGET = vec3(0.0, 0.1, 0.0);

const float TWIST = 1.5707964;  // radians per unit
const float RADIUS = 0.55;
const float R45 = 0.70710677;

float smin(float a, float b, float r) {
    float h = max(r - abs(a - b), 0.0) / r;
    return min(a, b) - r * h * h * h / 6.0;
}

float dGround(vec3 p) { return p.y + 1.2; }
float dBase(vec3 p) { return sdRoundBox(p - vec3(0.0, -1.05, 0.0), vec3(0.55, 0.15, 0.55), 0.05); }
float dTop(vec3 p) { return sdRoundBox(p - vec3(0.0, 1.45, 0.0), vec3(0.5, 0.125, 0.5), 0.05); }

// Two bars at 45 degrees, twisted about the y axis: the point is clamped to
// the twisted region (radius RADIUS), turned by -TWIST y, and the distance
// is at least the one to that region.
float dColumn(vec3 p) {
    vec2 xz = p.xz;
    float r = length(xz);
    if (r > RADIUS) xz *= RADIUS / r;
    float a = -TWIST * p.y;
    float c = cos(a), s = sin(a);
    vec3 q = vec3(c * xz.x + s * xz.y, p.y - 0.2, c * xz.y - s * xz.x);
    vec3 q45 = vec3(R45 * (q.x - q.z), q.y, R45 * (q.x + q.z));
    vec3 bar = vec3(0.275, 1.15, 0.275);
    float d = smin(sdRoundBox(q, bar, 0.08), sdRoundBox(q45, bar, 0.08), 0.08);
    return max(d, r - RADIUS);
}

float map(vec3 p) {
    return min(min(dGround(p), dBase(p)), min(dTop(p), dColumn(p)));
}

vec3 material(vec3 p) {
    float d = dGround(p);
    vec3 c = vec3(0.5, 0.5, 0.48);
    float e;
    e = dBase(p);   if (e <= d) { d = e; c = vec3(0.85, 0.82, 0.75); }
    e = dTop(p);    if (e <= d) { d = e; c = vec3(0.85, 0.82, 0.75); }
    e = dColumn(p); if (e <= d) { d = e; c = vec3(0.8, 0.55, 0.35); }
    return c;
}

// The tracer and shading: tracer.glsl, appended by the benchmark.
