// image: a picture's signed distance, sampled at the centres of a grid of texels
// (sdfc/core/pictures.py: the exact Euclidean distance transform of the
// thresholded picture, inside and outside, the zero set midway between an
// inside and an outside texel) and interpolated bilinearly here, with four
// reads and no texture filtering, so that the GPU, the numpy translation and
// the Shadertoy export (which inlines the numbers) compute the same field.

// Texel (i, j) of the grid of `cols` columns whose numbers start at vec4
// `first`: four texels to a vec4, row by row from the bottom.
float sdc_picture_texel(float first, float cols, float i, float j) {
    float k = j * cols + i;
    float q = floor(k / 4.0);
    vec4 v = sdc_data(first + q);
    float c = k - 4.0 * q;
    return c < 0.5 ? v.x : (c < 1.5 ? v.y : (c < 2.5 ? v.z : v.w));
}

// size: the grid's columns and rows; lo: the centre of texel (0, 0); step: the
// texel's width and height.  Within the box of the texels' centres the field
// is their bilinear interpolation; outside it, with q the point clamped to the
// box, sqrt(|p - q|^2 + d(q)^2): a lower bound of the distance, as the shape
// lies inside the convex box, and continuous with the inside, where d(q) > 0
// on the box's edges (background texels border the grid).
float sdc_picture(vec3 p, float first, vec2 size, vec2 lo, vec2 step) {
    vec2 q = clamp(p.xy, lo, lo + (size - 1.0) * step);
    vec2 u = (q - lo) / step;
    vec2 c = min(floor(u), size - 2.0);
    vec2 f = u - c;
    float a = sdc_picture_texel(first, size.x, c.x, c.y);
    float b = sdc_picture_texel(first, size.x, c.x + 1.0, c.y);
    float d = sdc_picture_texel(first, size.x, c.x, c.y + 1.0);
    float e = sdc_picture_texel(first, size.x, c.x + 1.0, c.y + 1.0);
    float v = mix(mix(a, b, f.x), mix(d, e, f.x), f.y);
    vec2 w = p.xy - q;
    float out2 = dot(w, w);
    return out2 > 0.0 ? sqrt(out2 + v * v) : v;
}
