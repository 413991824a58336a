"""The GLSL programs of the PNG renderer (GLSL 3.30 core).

- ``VERTEX_2D`` / ``FRAGMENT_2D``: flat triangles in pixels (y down), one colour per corner;
  everything 2D, the 3D overlay, the legend.
- ``VERTEX_MESH`` / ``FRAGMENT_MESH``: a triangle mesh with face normals, lit two-sided by a
  key and a fill light, once per triangle in the vertex shader (one ``flat`` colour: no
  interpolated varyings, which is most of a software rasterizer's cost per triangle).
- ``VERTEX_LINE`` / ``GEOMETRY_LINE`` / ``FRAGMENT_LINE``: 3D lines widened into screen-space
  quads of exact pixel width, solid, dashed (1) or dotted (2), as ``DASH_CODES`` says.
- ``VERTEX_BOX``: the same wide lines for wireframe boxes drawn instanced: a unit cube's
  edges (corners 0 or 1 per axis) stretched to each instance's ``lo`` .. ``hi``; it feeds
  ``GEOMETRY_LINE`` / ``FRAGMENT_LINE``.
"""

DASH_CODES = {"solid": 0.0, "dashed": 1.0, "dotted": 2.0}

VERTEX_2D = """
#version 330
uniform vec2 u_size;
in vec2 in_pos;
in vec4 in_color;
out vec4 v_color;
void main() {
    gl_Position = vec4(in_pos.x / u_size.x * 2.0 - 1.0, 1.0 - in_pos.y / u_size.y * 2.0, 0.0, 1.0);
    v_color = in_color;
}
"""
FRAGMENT_2D = """
#version 330
in vec4 v_color;
out vec4 f_color;
void main() { f_color = v_color; }
"""
VERTEX_MESH = """
#version 330
uniform mat4 u_mvp;
uniform float u_bias;   // pulls the mesh towards the camera (exact triangles over a simplified mesh)
uniform vec3 u_key;     // towards the key light
uniform vec3 u_fill;    // towards the fill light
in vec3 in_pos;
in vec3 in_normal;
in vec3 in_color;
flat out vec3 v_rgb;    // one colour per triangle: its corners share the face's normal and state
void main() {
    gl_Position = u_mvp * vec4(in_pos, 1.0);
    gl_Position.z -= u_bias * gl_Position.w;
    vec3 n = normalize(in_normal);
    float light = 0.32 + 0.72 * abs(dot(n, u_key)) + 0.10 * abs(dot(n, u_fill));  // two-sided Lambert
    v_rgb = min(in_color * light, vec3(1.0));
}
"""
FRAGMENT_MESH = """
#version 330
flat in vec3 v_rgb;
out vec4 f_color;
void main() { f_color = vec4(v_rgb, 1.0); }
"""
VERTEX_LINE = """
#version 330
uniform mat4 u_mvp;
uniform float u_bias;
in vec3 in_pos;
in vec4 in_color;
in float in_width;
in float in_dash;
in float in_bias;     // pulls a line towards the camera: later lines win over coincident ones
out vec4 g_color;
out float g_width;
out float g_dash;
void main() {
    gl_Position = u_mvp * vec4(in_pos, 1.0);
    gl_Position.z -= (u_bias + in_bias) * gl_Position.w;
    g_color = in_color;
    g_width = in_width;
    g_dash = in_dash;
}
"""
GEOMETRY_LINE = """
#version 330
layout(lines) in;
layout(triangle_strip, max_vertices = 4) out;
uniform vec2 u_viewport;
in vec4 g_color[];
in float g_width[];
in float g_dash[];
out vec4 v_color;
noperspective out float v_s;
flat out float v_dash;
flat out float v_width;
void main() {
    vec4 a = gl_in[0].gl_Position;
    vec4 b = gl_in[1].gl_Position;
    const float eps = 1e-5;
    if (a.w < eps && b.w < eps) return;
    if (a.w < eps) a = mix(a, b, (eps - a.w) / (b.w - a.w));
    else if (b.w < eps) b = mix(b, a, (eps - b.w) / (a.w - b.w));
    vec2 pa = a.xy / a.w * 0.5 * u_viewport;
    vec2 pb = b.xy / b.w * 0.5 * u_viewport;
    vec2 d = pb - pa;
    float len = length(d);
    d = len > 1e-6 ? d / len : vec2(1.0, 0.0);
    float h = 0.5 * g_width[0];
    vec2 n = vec2(-d.y, d.x) * h;
    vec2 e = d * h;
    vec2 to_ndc = 2.0 / u_viewport;
    v_color = g_color[0]; v_dash = g_dash[0]; v_width = g_width[0];
    v_s = -h; gl_Position = vec4(a.xy + (n - e) * to_ndc * a.w, a.zw); EmitVertex();
    v_s = -h; gl_Position = vec4(a.xy + (-n - e) * to_ndc * a.w, a.zw); EmitVertex();
    v_s = len + h; gl_Position = vec4(b.xy + (n + e) * to_ndc * b.w, b.zw); EmitVertex();
    v_s = len + h; gl_Position = vec4(b.xy + (-n + e) * to_ndc * b.w, b.zw); EmitVertex();
    EndPrimitive();
}
"""
FRAGMENT_LINE = """
#version 330
in vec4 v_color;
noperspective in float v_s;
flat in float v_dash;
flat in float v_width;
out vec4 f_color;
void main() {
    if (v_dash > 0.5) {
        float on = v_dash > 1.5 ? max(1.6 * v_width, 3.0) : max(4.0 * v_width, 6.0);
        float off = v_dash > 1.5 ? 1.4 * on : max(2.5 * v_width, 4.0);
        if (mod(max(v_s, 0.0), on + off) > on) discard;
    }
    f_color = v_color;
}
"""
VERTEX_BOX = """
#version 330
uniform mat4 u_mvp;
uniform float u_bias;
in vec3 in_corner;    // per vertex: a corner of the unit cube, 0 or 1 on each axis
in vec3 in_lo;        // per box (instance): its corners, look and depth bias
in vec3 in_hi;
in vec4 in_color;
in float in_width;
in float in_dash;
in float in_bias;
out vec4 g_color;
out float g_width;
out float g_dash;
void main() {
    vec3 corner = mix(in_lo, in_hi, greaterThan(in_corner, vec3(0.5)));   // picks lo or hi exactly
    gl_Position = u_mvp * vec4(corner, 1.0);
    gl_Position.z -= (u_bias + in_bias) * gl_Position.w;
    g_color = in_color;
    g_width = in_width;
    g_dash = in_dash;
}
"""
