// Small RAII owners of OpenGL objects (buffers, vertex arrays, textures) and shader programs built
// from the shaders embedded at build time (shaders/*.vert|geom|frag, cmake/EmbedShaders.cmake).
// Every object must be created and destroyed with the same GL context current.
#pragma once

#include <glad/gl.h>
#include <glm/glm.hpp>

#include <cstddef>
#include <string>
#include <string_view>
#include <unordered_map>

namespace vantage::render {

// Move-only owner of one GL name; Deleter(GLuint) frees it.
template <void (*Deleter)(GLuint)>
class GlName {
public:
    GlName() = default;
    explicit GlName(GLuint id) : id_(id) {}
    ~GlName() { reset(); }
    GlName(const GlName&) = delete;
    GlName& operator=(const GlName&) = delete;
    GlName(GlName&& o) noexcept : id_(o.id_) { o.id_ = 0; }
    GlName& operator=(GlName&& o) noexcept {
        if (this != &o) {
            reset();
            id_ = o.id_;
            o.id_ = 0;
        }
        return *this;
    }
    GLuint id() const { return id_; }
    explicit operator bool() const { return id_ != 0; }
    void reset() {
        if (id_) Deleter(id_);
        id_ = 0;
    }

private:
    GLuint id_ = 0;
};

void deleteBuffer(GLuint id);
void deleteVertexArray(GLuint id);
void deleteTexture(GLuint id);
void deleteFramebuffer(GLuint id);
void deleteRenderbuffer(GLuint id);
void deleteProgram(GLuint id);

using BufferName = GlName<deleteBuffer>;
using VertexArrayName = GlName<deleteVertexArray>;
using TextureName = GlName<deleteTexture>;
using FramebufferName = GlName<deleteFramebuffer>;
using RenderbufferName = GlName<deleteRenderbuffer>;
using ProgramName = GlName<deleteProgram>;

BufferName makeBuffer();
VertexArrayName makeVertexArray();
TextureName makeTexture();

// A 2D texture of `size` with nearest filtering, clamped, no mipmaps, contents undefined: a
// render target of the G-buffers (occluder_gbuffer.h, terrain_gbuffer.h).
TextureName makeRenderTexture(GLenum internalFormat, GLenum format, GLenum type, glm::ivec2 size);

// glGenFramebuffers, owned.
FramebufferName makeFramebuffer();

// Throws std::runtime_error("<what> framebuffer incomplete") unless the bound framebuffer is
// complete (then binds framebuffer 0 first).
void requireCompleteFramebuffer(const char* what);
// Binds `fbo` for a geometry pass over all of it (a G-buffer): viewport 0,0..size, no blending,
// depth test (less) and writes on. The caller clears it.
void beginGeometryPass(GLuint fbo, glm::ivec2 size);

// Copies a G-buffer's depth into the target being drawn with glBlitFramebuffer, which needs the
// same depth format on both sides (the window's default framebuffer is usually 24-bit depth +
// 8-bit stencil, as the G-buffers are): it remembers, per target, whether the copy worked, so a
// target it fails for is not tried again and the caller writes the depth from its shader.
class DepthCopy {
public:
    // Copies `from`'s depth (size) into `target` at origin; false when the formats do not allow
    // it. Leaves `target` bound as the framebuffer.
    bool copy(GLuint from, GLuint target, glm::ivec2 size, glm::ivec2 origin);
    bool works() const { return state_ == 1; }

private:
    int state_ = -1;  // -1 untried, 0 fails for target_, 1 works
    GLuint target_ = 0;
};

// Uploads `bytes` to a buffer (glBufferData, or glBufferSubData when the size is unchanged).
// Returns the new size in bytes.
std::size_t uploadBuffer(GLenum target, GLuint buffer, const void* data, std::size_t bytes,
                         std::size_t currentBytes, GLenum usage = GL_DYNAMIC_DRAW);

// The vertex layout of the lit mesh layers: attribute 0 = positions, 1 = normals (vec3 float
// each, tightly packed), element array = indices; recorded in `vao`.
void bindMeshAttributes(GLuint vao, GLuint positions, GLuint normals, GLuint indices);

// A linked GLSL program. Uniform locations are cached by name.
class ShaderProgram {
public:
    ShaderProgram() = default;
    // Builds from the embedded shaders with these file names (geometry optional); throws
    // std::runtime_error with the compiler's log naming the file on failure.
    static ShaderProgram fromEmbedded(std::string_view vertexFile, std::string_view fragmentFile,
                                      std::string_view geometryFile = {});
    void use() const;
    GLint location(const char* name) const;
    void set(const char* name, int v) const;
    void set(const char* name, bool v) const { set(name, int(v)); }
    void set(const char* name, float v) const;
    void set(const char* name, const glm::vec2& v) const;
    void set(const char* name, const glm::vec3& v) const;
    void set(const char* name, const glm::vec4& v) const;
    void set(const char* name, const glm::mat4& m) const;
    GLuint id() const { return program_.id(); }

private:
    ProgramName program_;
    mutable std::unordered_map<std::string, GLint> locations_;
};

// The most recent GL error as text ("" when none), draining the error queue.
std::string glErrors();

}  // namespace vantage::render
