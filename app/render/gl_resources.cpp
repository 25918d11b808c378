#include "app/render/gl_resources.h"

#include "vantage_shaders.h"

#include <glm/gtc/type_ptr.hpp>

#include <cstdio>
#include <stdexcept>
#include <vector>

namespace vantage::render {

void deleteBuffer(GLuint id) { glDeleteBuffers(1, &id); }
void deleteVertexArray(GLuint id) { glDeleteVertexArrays(1, &id); }
void deleteTexture(GLuint id) { glDeleteTextures(1, &id); }
void deleteFramebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
void deleteRenderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
void deleteProgram(GLuint id) { glDeleteProgram(id); }

BufferName makeBuffer() {
    GLuint id = 0;
    glGenBuffers(1, &id);
    return BufferName(id);
}
VertexArrayName makeVertexArray() {
    GLuint id = 0;
    glGenVertexArrays(1, &id);
    return VertexArrayName(id);
}
TextureName makeTexture() {
    GLuint id = 0;
    glGenTextures(1, &id);
    return TextureName(id);
}

TextureName makeRenderTexture(GLenum internalFormat, GLenum format, GLenum type, glm::ivec2 size) {
    TextureName t = makeTexture();
    glBindTexture(GL_TEXTURE_2D, t.id());
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexImage2D(GL_TEXTURE_2D, 0, GLint(internalFormat), size.x, size.y, 0, format, type, nullptr);
    glBindTexture(GL_TEXTURE_2D, 0);
    return t;
}

FramebufferName makeFramebuffer() {
    GLuint id = 0;
    glGenFramebuffers(1, &id);
    return FramebufferName(id);
}

void requireCompleteFramebuffer(const char* what) {
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) == GL_FRAMEBUFFER_COMPLETE) return;
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    throw std::runtime_error(std::string(what) + " framebuffer incomplete");
}

bool DepthCopy::copy(GLuint from, GLuint target, glm::ivec2 size, glm::ivec2 origin) {
    if (target_ != target) {
        target_ = target;
        state_ = -1;
    }
    bool copied = false;
    if (state_ != 0) {
        while (glGetError() != GL_NO_ERROR) {
        }
        glBindFramebuffer(GL_READ_FRAMEBUFFER, from);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, target);
        glBlitFramebuffer(0, 0, size.x, size.y, origin.x, origin.y, origin.x + size.x, origin.y + size.y,
                          GL_DEPTH_BUFFER_BIT, GL_NEAREST);
        copied = glGetError() == GL_NO_ERROR;
        state_ = copied ? 1 : 0;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, target);
    return copied;
}

void bindMeshAttributes(GLuint vao, GLuint positions, GLuint normals, GLuint indices) {
    glBindVertexArray(vao);
    glBindBuffer(GL_ARRAY_BUFFER, positions);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glBindBuffer(GL_ARRAY_BUFFER, normals);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, indices);
    glBindVertexArray(0);
}

std::size_t uploadBuffer(GLenum target, GLuint buffer, const void* data, std::size_t bytes,
                         std::size_t currentBytes, GLenum usage) {
    glBindBuffer(target, buffer);
    if (bytes == currentBytes && bytes > 0) {
        glBufferSubData(target, 0, GLsizeiptr(bytes), data);
    } else {
        glBufferData(target, GLsizeiptr(bytes), bytes ? data : nullptr, usage);
    }
    return bytes;
}

namespace {

// Replaces each line `#include "NAME"` by the embedded shader NAME (one level, no recursion:
// the shared pieces are plain function libraries).
std::string resolveIncludes(std::string_view file, std::string_view source) {
    std::string out;
    std::size_t pos = 0;
    while (pos < source.size()) {
        std::size_t end = source.find('\n', pos);
        std::string_view line = source.substr(pos, end == std::string_view::npos ? std::string_view::npos : end - pos + 1);
        pos = end == std::string_view::npos ? source.size() : end + 1;
        std::string_view t = line;
        while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.remove_prefix(1);
        if (t.rfind("#include", 0) == 0) {
            std::size_t q0 = t.find('"'), q1 = q0 == std::string_view::npos ? q0 : t.find('"', q0 + 1);
            if (q1 == std::string_view::npos)
                throw std::runtime_error("shaders/" + std::string(file) + ": malformed #include line");
            std::string_view name = t.substr(q0 + 1, q1 - q0 - 1);
            std::string_view inc = vantage::shaders::shaderSource(name);
            if (inc.empty())
                throw std::runtime_error("shaders/" + std::string(file) + ": #include \"" + std::string(name) +
                                         "\" is not an embedded shader");
            out += inc;
            if (!out.empty() && out.back() != '\n') out += '\n';
        } else {
            out += line;
        }
    }
    return out;
}

// The info log of a shader or program (getIv / getLog: glGetShaderiv and glGetShaderInfoLog, or
// the program pair).
template <class GetIv, class GetLog>
std::string infoLog(GLuint object, GetIv getIv, GetLog getLog) {
    GLint logLen = 0;
    getIv(object, GL_INFO_LOG_LENGTH, &logLen);
    std::vector<char> log(std::size_t(logLen > 1 ? logLen : 1), '\0');
    getLog(object, GLsizei(log.size()), nullptr, log.data());
    return log.data();
}

GLuint compile(GLenum type, std::string_view file) {
    std::string_view embedded = vantage::shaders::shaderSource(file);
    if (embedded.empty()) throw std::runtime_error("shader '" + std::string(file) + "' is not embedded in the binary");
    const std::string source = resolveIncludes(file, embedded);
    GLuint s = glCreateShader(type);
    const char* text = source.data();
    GLint len = GLint(source.size());
    glShaderSource(s, 1, &text, &len);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(s, glGetShaderiv, glGetShaderInfoLog);
        glDeleteShader(s);
        throw std::runtime_error("shaders/" + std::string(file) + ": compile error:\n" + log);
    }
    return s;
}

}  // namespace

ShaderProgram ShaderProgram::fromEmbedded(std::string_view vertexFile, std::string_view fragmentFile,
                                          std::string_view geometryFile) {
    std::vector<GLuint> shaders;
    try {
        shaders.push_back(compile(GL_VERTEX_SHADER, vertexFile));
        if (!geometryFile.empty()) shaders.push_back(compile(GL_GEOMETRY_SHADER, geometryFile));
        shaders.push_back(compile(GL_FRAGMENT_SHADER, fragmentFile));
    } catch (...) {
        for (GLuint s : shaders) glDeleteShader(s);
        throw;
    }
    GLuint p = glCreateProgram();
    for (GLuint s : shaders) glAttachShader(p, s);
    glLinkProgram(p);
    for (GLuint s : shaders) {
        glDetachShader(p, s);
        glDeleteShader(s);
    }
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        const std::string log = infoLog(p, glGetProgramiv, glGetProgramInfoLog);
        glDeleteProgram(p);
        throw std::runtime_error("shaders/" + std::string(vertexFile) + " + " + std::string(fragmentFile) +
                                 ": link error:\n" + log);
    }
    ShaderProgram prog;
    prog.program_ = ProgramName(p);
    return prog;
}

void ShaderProgram::use() const { glUseProgram(program_.id()); }

GLint ShaderProgram::location(const char* name) const {
    auto it = locations_.find(name);
    if (it != locations_.end()) return it->second;
    GLint loc = glGetUniformLocation(program_.id(), name);
    locations_.emplace(name, loc);
    return loc;
}

void ShaderProgram::set(const char* name, int v) const { glUniform1i(location(name), v); }
void ShaderProgram::set(const char* name, float v) const { glUniform1f(location(name), v); }
void ShaderProgram::set(const char* name, const glm::vec2& v) const { glUniform2fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::vec3& v) const { glUniform3fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::vec4& v) const { glUniform4fv(location(name), 1, glm::value_ptr(v)); }
void ShaderProgram::set(const char* name, const glm::mat4& m) const {
    glUniformMatrix4fv(location(name), 1, GL_FALSE, glm::value_ptr(m));
}

std::string glErrors() {
    std::string out;
    for (int i = 0; i < 16; ++i) {
        GLenum e = glGetError();
        if (e == GL_NO_ERROR) break;
        char buf[32];
        std::snprintf(buf, sizeof buf, "%s0x%04x", out.empty() ? "" : ", ", unsigned(e));
        out += buf;
    }
    return out;
}

void beginGeometryPass(GLuint fbo, glm::ivec2 size) {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo);
    glViewport(0, 0, size.x, size.y);
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
}

}  // namespace vantage::render
