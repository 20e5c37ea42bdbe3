// Shared by the render_* stages: camera, light, shading and the colour map.
// Every constant arrives as a uniform set once by glsph/render (nothing is tuned here).
// Macros: COLORMAP_SIZE (required: the colour map's length)

uniform mat4 view;            // world -> eye (right-handed, camera looks down -z)
uniform mat4 projection;      // eye -> clip (perspective)
uniform vec2 viewport_size;   // target size in pixels
uniform vec3 light_dir;       // eye space, unit vector towards the light

// Pixels per world unit at eye-space distance `eye_distance` (vertical axis; pixels are square).
float pixels_per_unit(float eye_distance) {
    return projection[1][1] * 0.5 * viewport_size.y / eye_distance;
}

// Window depth (the default [0, 1] depth range) of an eye-space point.
float window_depth(vec3 eye) {
    vec4 clip = projection * vec4(eye, 1.0);
    return 0.5 * clip.z / clip.w + 0.5;
}

// Particle p of a state texture laid out as CONVENTIONS.md says: texel (p % W, p / W).
vec4 fetch_particle(sampler2D state, int id) {
    int width = textureSize(state, 0).x;
    return texelFetch(state, ivec2(id % width, id / width), 0);
}

// Blinn-Phong with a fixed ambient term: enough to read shape, no more.
uniform float ambient;
uniform float shininess;
uniform float specular;

vec3 shade(vec3 albedo, vec3 normal, vec3 eye) {
    vec3 to_eye = normalize(-eye);
    float diffuse = max(dot(normal, light_dir), 0.0);
    float highlight = pow(max(dot(normal, normalize(light_dir + to_eye)), 0.0), shininess);
    return albedo * (ambient + (1.0 - ambient) * diffuse) + specular * highlight;
}

// Piecewise-linear colour map; the same table draws the colour bar (glsph/render/colormap.py).
uniform vec3 colormap[COLORMAP_SIZE];

vec3 colormap_lookup(float t) {
    float x = clamp(t, 0.0, 1.0) * float(COLORMAP_SIZE - 1);
    int i = min(int(x), COLORMAP_SIZE - 2);
    return mix(colormap[i], colormap[i + 1], x - float(i));
}
