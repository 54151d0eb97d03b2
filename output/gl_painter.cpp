#include <cstddef>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "output/gl.hpp"
#include "output/render_target.hpp"

namespace stiffmap::output {
namespace {

constexpr const char* kVertexShader = R"(
in vec2 a_pos;
in vec4 a_color;
in vec2 a_uv;
in vec4 a_corners;
uniform vec2 u_size;
out vec4 v_color;
out vec2 v_uv;
out vec4 v_corners;
void main() {
  gl_Position = vec4(2.0 * a_pos.x / u_size.x - 1.0, 1.0 - 2.0 * a_pos.y / u_size.y, 0.0, 1.0);
  v_color = a_color;
  v_uv = a_uv;
  v_corners = a_corners;
}
)";

// Mode 1 interpolates the value bilinearly inside the cell, then looks the colour up, so every
// pixel carries a colour of the map (blending RGB across a cell would leave the map).
constexpr const char* kFragmentShader = R"(
in vec4 v_color;
in vec2 v_uv;
in vec4 v_corners;
uniform int u_mode;
uniform sampler2D u_texture;
uniform sampler2D u_grid;
uniform vec2 u_range;
out vec4 o_color;
vec4 map_color(float value) {
  float u = (value - u_range.x) / (u_range.y - u_range.x);
  float t = u > 0.0 ? min(u, 1.0) : 0.0;
  return vec4(texture(u_texture, vec2((t * 255.0 + 0.5) / 256.0, 0.5)).rgb, 1.0);
}
void main() {
  if (u_mode == 0) {
    o_color = v_color;
  } else if (u_mode == 1) {
    float bottom = mix(v_corners.x, v_corners.y, v_uv.x);
    float top = mix(v_corners.z, v_corners.w, v_uv.x);
    o_color = map_color(mix(bottom, top, v_uv.y));
  } else if (u_mode == 3) {
    // A run of cells: the grid texture's own bilinear filter between the nodes (texel centres),
    // at the pixel centre clamped into the run (a partly covered edge pixel takes the colour at
    // the run's edge).
    vec2 size = vec2(textureSize(u_grid, 0));
    vec2 node = vec2(clamp(v_uv.x, v_corners.x, v_corners.y),
                     v_corners.z + 1.0 - clamp(v_uv.y, 0.0, 1.0));
    o_color = map_color(texture(u_grid, (node + 0.5) / size).r);
  } else {
    o_color = vec4(v_color.rgb, v_color.a * texture(u_texture, v_uv).r);
  }
}
)";

GLuint compile(GLenum type, const std::string& source) {
  const GLuint shader = glCreateShader(type);
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetShaderInfoLog(shader, sizeof log, nullptr, log);
    glDeleteShader(shader);
    throw std::runtime_error(std::string("GLSL compile error: ") + log);
  }
  return shader;
}

// The textures of one scene.
struct GlResources {
  std::vector<GLuint> textures;
  ~GlResources() {
    if (!textures.empty()) glDeleteTextures(static_cast<GLsizei>(textures.size()), textures.data());
  }
};

GLuint make_program(int glsl_version) {
  const std::string header = glsl_version >= 330 ? "#version 330 core\n" : "#version 130\n";
  const GLuint vs = compile(GL_VERTEX_SHADER, header + kVertexShader);
  const GLuint fs = compile(GL_FRAGMENT_SHADER, header + kFragmentShader);
  const GLuint program = glCreateProgram();
  glAttachShader(program, vs);
  glAttachShader(program, fs);
  glBindAttribLocation(program, 0, "a_pos");
  glBindAttribLocation(program, 1, "a_color");
  glBindAttribLocation(program, 2, "a_uv");
  glBindAttribLocation(program, 3, "a_corners");
  glBindFragDataLocation(program, 0, "o_color");
  glLinkProgram(program);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[2048];
    glGetProgramInfoLog(program, sizeof log, nullptr, log);
    glDeleteProgram(program);
    throw std::runtime_error(std::string("GLSL link error: ") + log);
  }
  return program;
}

GLuint make_texture(GLenum format, int width, int height, const void* pixels, GLint filter,
                    GLenum type = GL_UNSIGNED_BYTE) {
  GLuint texture = 0;
  glGenTextures(1, &texture);
  glBindTexture(GL_TEXTURE_2D, texture);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  const GLint internal = type == GL_FLOAT ? GL_R32F : format == GL_RED ? GL_R8 : GL_RGB8;
  glTexImage2D(GL_TEXTURE_2D, 0, internal, width, height, 0, format, type, pixels);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, filter);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return texture;
}

// Kept in RenderTarget::painter_state: compiling the program (and the driver's shader variants)
// and growing a vertex buffer batch by batch once per figure cost more than drawing small ones.
struct Painter {
  GLuint program = 0, vao = 0, vbo = 0;
  std::size_t vbo_bytes = 0;
  GLint size = -1, texture = -1, grid = -1, mode = -1, range = -1;

  explicit Painter(int glsl_version) {
    program = make_program(glsl_version);
    size = glGetUniformLocation(program, "u_size");
    texture = glGetUniformLocation(program, "u_texture");
    grid = glGetUniformLocation(program, "u_grid");
    mode = glGetUniformLocation(program, "u_mode");
    range = glGetUniformLocation(program, "u_range");
    glGenVertexArrays(1, &vao);
    glBindVertexArray(vao);
    glGenBuffers(1, &vbo);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    const auto stride = static_cast<GLsizei>(sizeof(Vertex));
    glVertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(Vertex, x)));
    glVertexAttribPointer(1, 4, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(Vertex, r)));
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(Vertex, u)));
    glVertexAttribPointer(3, 4, GL_FLOAT, GL_FALSE, stride,
                          reinterpret_cast<void*>(offsetof(Vertex, corners)));
    for (GLuint i = 0; i < 4; ++i) glEnableVertexAttribArray(i);
    check_gl("setting up the painter");
  }
  Painter(const Painter&) = delete;
  Painter& operator=(const Painter&) = delete;
  ~Painter() {
    if (vbo != 0) glDeleteBuffers(1, &vbo);
    if (vao != 0) glDeleteVertexArrays(1, &vao);
    if (program != 0) glDeleteProgram(program);
  }

  // Uploads every batch's vertices into the one buffer (grown, never shrunk); returns each
  // batch's first vertex.
  std::vector<GLint> upload(const Scene& scene) {
    std::vector<GLint> first;
    std::size_t total = 0;
    for (const Batch& b : scene.batches) {
      first.push_back(static_cast<GLint>(total));
      total += b.vertices.size();
    }
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    const std::size_t bytes = total * sizeof(Vertex);
    if (bytes > vbo_bytes) {
      vbo_bytes = std::max(bytes, vbo_bytes + vbo_bytes / 2);
      glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(vbo_bytes), nullptr, GL_DYNAMIC_DRAW);
    }
    for (std::size_t i = 0; i < scene.batches.size(); ++i) {
      const auto& v = scene.batches[i].vertices;
      if (v.empty()) continue;
      glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(first[i] * sizeof(Vertex)),
                      static_cast<GLsizeiptr>(v.size() * sizeof(Vertex)), v.data());
    }
    check_gl("uploading vertices");
    return first;
  }
};

}  // namespace

Image render_scene(const Scene& scene, RenderTarget& target) {
  Image image;
  render_scene(scene, target, image);
  return image;
}

void render_scene(const Scene& scene, RenderTarget& target, Image& image) {
  target.begin(scene.width, scene.height);
  if (!target.painter_state)
    target.painter_state = std::make_shared<Painter>(target.glsl_version());
  Painter& painter = *static_cast<Painter*>(target.painter_state.get());
  {
    GlResources gl;
    const std::vector<GLint> first = painter.upload(scene);

    std::vector<GLuint> map_textures, text_textures;
    for (const ColorMap* map : scene.color_maps) {
      map_textures.push_back(make_texture(GL_RGB, 256, 1, map->table.data(), GL_LINEAR));
      gl.textures.push_back(map_textures.back());
    }
    for (const TextBitmap* bm : scene.bitmaps) {
      text_textures.push_back(
          make_texture(GL_RED, bm->width, bm->height, bm->alpha.data(), GL_NEAREST));
      gl.textures.push_back(text_textures.back());
    }
    std::vector<GLuint> grid_textures;
    for (const ValueGrid& grid : scene.value_grids) {
      grid_textures.push_back(
          make_texture(GL_RED, grid.nx, grid.ny, grid.t.data(), GL_LINEAR, GL_FLOAT));
      gl.textures.push_back(grid_textures.back());
    }
    check_gl("uploading textures");

    glUseProgram(painter.program);
    glUniform2f(painter.size, static_cast<float>(scene.width), static_cast<float>(scene.height));
    glUniform1i(painter.texture, 0);
    glUniform1i(painter.grid, 1);
    const GLint mode = painter.mode, range = painter.range;
    glActiveTexture(GL_TEXTURE0);

    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    glDisable(GL_SCISSOR_TEST);
    glClearColor(scene.background.r / 255.f, scene.background.g / 255.f, scene.background.b / 255.f,
                 1.f);
    glClear(GL_COLOR_BUFFER_BIT);

    for (std::size_t i = 0; i < scene.batches.size(); ++i) {
      const Batch& batch = scene.batches[i];
      if (batch.vertices.empty()) continue;
      if (batch.clip) {
        glEnable(GL_SCISSOR_TEST);
        // Scissor boxes count rows from the bottom.
        glScissor(batch.clip->x0, scene.height - batch.clip->y1, batch.clip->x1 - batch.clip->x0,
                  batch.clip->y1 - batch.clip->y0);
      } else {
        glDisable(GL_SCISSOR_TEST);
      }
      // Field colours are opaque: blending them is the identity, at a read-modify-write per
      // sample.
      if (batch.kind == BatchKind::field || batch.kind == BatchKind::field_grid) {
        glDisable(GL_BLEND);
      } else {
        glEnable(GL_BLEND);
      }
      switch (batch.kind) {
        case BatchKind::solid:
          glUniform1i(mode, 0);
          break;
        case BatchKind::field:
          glUniform1i(mode, 1);
          glUniform2f(range, batch.lo, batch.hi);
          glBindTexture(GL_TEXTURE_2D, map_textures.at(batch.resource));
          break;
        case BatchKind::field_grid:
          glUniform1i(mode, 3);
          glUniform2f(range, batch.lo, batch.hi);
          glActiveTexture(GL_TEXTURE1);
          glBindTexture(GL_TEXTURE_2D, grid_textures.at(batch.grid));
          glActiveTexture(GL_TEXTURE0);
          glBindTexture(GL_TEXTURE_2D, map_textures.at(batch.resource));
          break;
        case BatchKind::text:
          glUniform1i(mode, 2);
          glBindTexture(GL_TEXTURE_2D, text_textures.at(batch.resource));
          break;
      }
      glDrawArrays(GL_TRIANGLES, first[i], static_cast<GLsizei>(batch.vertices.size()));
    }
    glDisable(GL_SCISSOR_TEST);
    check_gl("drawing the scene");
  }
  target.read_rgba_into(image);
}

Image render_scene(const Scene& scene) { return render_scene(scene, thread_render_target()); }

}  // namespace stiffmap::output
