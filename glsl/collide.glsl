// Collision with the scene's obstacles (annular cylinders around y, the cup)
// and the domain box; the exact rule is in glsph/model/obstacles.py.
// Macros: HAS_OBSTACLES, MAX_OBSTACLES (required: the obstacle arrays' length)

uniform vec3 u_domain;
uniform float u_restitution;
#if defined(HAS_OBSTACLES)
uniform int u_obstacle_count;
uniform vec4 u_obstacle_a[MAX_OBSTACLES];   // (cx, cz, r_in, r_out)
uniform vec4 u_obstacle_b[MAX_OBSTACLES];   // (y0, y1, -, -)
#endif

void reflect_into(inout vec3 v, vec3 n) {
    float vn = dot(v, n);
    if (vn < 0.0)
        v -= (1.0 + u_restitution) * vn * n;
}

#if defined(HAS_OBSTACLES)
void collide_annulus(inout vec3 x, inout vec3 v, vec4 a, vec4 b) {
    vec2 d = x.xz - a.xy;
    float rho = length(d);
    // strictly inside; a disc (r_in = 0) includes its axis
    bool within = (a.z > 0.0 ? rho > a.z : true) && rho < a.w;
    if (!(within && x.y > b.x && x.y < b.y))
        return;
    vec2 radial = rho > 0.0 ? d / rho : vec2(1.0, 0.0);
    float depth_top = b.y - x.y;
    float depth_bottom = x.y - b.x;
    float depth_out = a.w - rho;
    float depth_in = a.z > 0.0 ? rho - a.z : 3.0e38;  // a disc has no inner face
    float best = min(min(depth_top, depth_bottom), min(depth_out, depth_in));
    vec3 n;
    if (depth_top == best) {
        x.y = b.y; n = vec3(0.0, 1.0, 0.0);
    } else if (depth_bottom == best) {
        x.y = b.x; n = vec3(0.0, -1.0, 0.0);
    } else if (depth_out == best) {
        x.xz = a.xy + radial * a.w; n = vec3(radial.x, 0.0, radial.y);
    } else {
        x.xz = a.xy + radial * a.z; n = vec3(-radial.x, 0.0, -radial.y);
    }
    reflect_into(v, n);
}
#endif

void collide(inout vec3 x, inout vec3 v) {
#if defined(HAS_OBSTACLES)
    for (int o = 0; o < u_obstacle_count; ++o)
        collide_annulus(x, v, u_obstacle_a[o], u_obstacle_b[o]);
#endif
    for (int axis = 0; axis < 3; ++axis) {
        if (x[axis] < 0.0) {
            x[axis] = 0.0;
            if (v[axis] < 0.0) v[axis] *= -u_restitution;
        } else if (x[axis] > u_domain[axis]) {
            x[axis] = u_domain[axis];
            if (v[axis] > 0.0) v[axis] *= -u_restitution;
        }
    }
}
