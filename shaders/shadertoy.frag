// Shadertoy entry point: sets the camera of the frame, then traces one ray
// per pixel with sdc_trace().

// v rotated by `angle` radians about the unit vector `axis` (Rodrigues).
vec3 sdc_rotate(vec3 v, vec3 axis, float angle) {
    float c = cos(angle);
    return v * c + cross(axis, v) * sin(angle) + axis * (dot(axis, v) * (1.0 - c));
}

// The eye after turning `yaw` radians about the up vector and tilting `pitch`
// radians up (elevation kept within sdc_orbit_limit of the horizon), at
// `zoom` times the distance to the target.  The same orbit as the html
// export's and sdfc.glsl.export.orbit_camera().
vec3 sdc_orbit(float yaw, float pitch, float zoom) {
    vec3 up = normalize(sdc_home_up);
    vec3 offset = sdc_home_eye - sdc_home_target;
    float elevation = asin(clamp(dot(offset, up) / length(offset), -1.0, 1.0));
    float tilt = clamp(elevation + pitch, min(-sdc_orbit_limit, elevation),
                       max(sdc_orbit_limit, elevation)) - elevation;
    offset = sdc_rotate(offset, normalize(cross(offset, up)), tilt);
    offset = sdc_rotate(offset, up, yaw);
    return sdc_home_target + offset * zoom;
}

// The tracer inputs that may change from frame to frame.  With the mouse
// untouched (iMouse zero) the camera is exactly the scene's; otherwise the
// mouse position orbits it about the target: the width of the view is one turn
// about the up vector, the height the elevation, the centre the scene's view.
void sdc_setup(vec2 resolution, float time, vec4 mouse) {
    sdc_resolution = resolution;
    sdc_cam_pos = sdc_home_eye;
    sdc_cam_right = sdc_home_right;
    sdc_cam_up = sdc_home_cam_up;
    sdc_cam_forward = sdc_home_forward;
    if (mouse.x != 0.0 || mouse.y != 0.0) {
        vec2 m = mouse.xy / resolution - 0.5;
        vec3 eye = sdc_orbit(sdc_orbit_turn * m.x, sdc_orbit_tilt * m.y, 1.0);
        vec3 forward = normalize(sdc_home_target - eye);
        vec3 right = normalize(cross(forward, sdc_home_up));
        sdc_cam_pos = eye;
        sdc_cam_forward = forward;
        sdc_cam_right = right * sdc_tan_half_fov;
        sdc_cam_up = cross(right, forward) * sdc_tan_half_fov;
    }
}

void mainImage(out vec4 fragColor, in vec2 fragCoord) {
    sdc_setup(iResolution.xy, iTime, iMouse);
    vec4 color;
    vec4 geom;
    vec4 stats;
    sdc_trace(fragCoord, color, geom, stats);
    fragColor = vec4(color.rgb, 1.0);
}
