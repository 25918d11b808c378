#include "app/render/offscreen_target.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>

namespace vantage::render {

namespace {

RenderbufferName makeRenderbuffer(GLenum format, glm::ivec2 size, int samples) {
    GLuint id = 0;
    glGenRenderbuffers(1, &id);
    glBindRenderbuffer(GL_RENDERBUFFER, id);
    if (samples > 1) glRenderbufferStorageMultisample(GL_RENDERBUFFER, samples, format, size.x, size.y);
    else glRenderbufferStorage(GL_RENDERBUFFER, format, size.x, size.y);
    return RenderbufferName(id);
}

void checkComplete(const char* what) {
    GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (status != GL_FRAMEBUFFER_COMPLETE) {
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        char buf[96];
        std::snprintf(buf, sizeof buf, "offscreen %s framebuffer incomplete (status 0x%04x)", what, unsigned(status));
        throw std::runtime_error(buf);
    }
}

}  // namespace

glm::ivec2 maxTargetSize() {
    GLint rb = 0, vp[2] = {0, 0};
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &rb);
    glGetIntegerv(GL_MAX_VIEWPORT_DIMS, vp);
    return glm::ivec2(std::min(rb, vp[0]), std::min(rb, vp[1]));
}

OffscreenTarget::OffscreenTarget(glm::ivec2 size, int samples) : size_(size), samples_(samples) {
    glm::ivec2 maxSize = maxTargetSize();
    if (size.x <= 0 || size.y <= 0 || size.x > maxSize.x || size.y > maxSize.y)
        throw std::runtime_error("image size " + std::to_string(size.x) + "x" + std::to_string(size.y) +
                                 " is outside what this OpenGL supports (1x1 .. " + std::to_string(maxSize.x) +
                                 "x" + std::to_string(maxSize.y) + ")");
    GLint maxSamples = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &maxSamples);
    samples_ = std::clamp(samples, 1, std::max(1, int(maxSamples)));

    fbo_ = makeFramebuffer();
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    color_ = makeRenderbuffer(GL_RGBA8, size, samples_);
    depth_ = makeRenderbuffer(GL_DEPTH_COMPONENT24, size, samples_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.id());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.id());
    checkComplete("render");
    if (samples_ > 1) {
        resolveFbo_ = makeFramebuffer();
        glBindFramebuffer(GL_FRAMEBUFFER, resolveFbo_.id());
        resolveColor_ = makeRenderbuffer(GL_RGBA8, size, 1);
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, resolveColor_.id());
        checkComplete("resolve");
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

void OffscreenTarget::bind() const {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_.id());
    glViewport(0, 0, size_.x, size_.y);
}

Image OffscreenTarget::read() const {
    GLuint source = fbo_.id();
    if (samples_ > 1) {
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_.id());
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, resolveFbo_.id());
        glBlitFramebuffer(0, 0, size_.x, size_.y, 0, 0, size_.x, size_.y, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        source = resolveFbo_.id();
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, source);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    Image img;
    img.width = size_.x;
    img.height = size_.y;
    std::vector<std::uint8_t> bottomUp(std::size_t(size_.x) * std::size_t(size_.y) * 4);
    glReadPixels(0, 0, size_.x, size_.y, GL_RGBA, GL_UNSIGNED_BYTE, bottomUp.data());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    img.rgba.resize(bottomUp.size());
    const std::size_t row = std::size_t(size_.x) * 4;
    for (int y = 0; y < size_.y; ++y)
        std::memcpy(img.rgba.data() + std::size_t(y) * row, bottomUp.data() + std::size_t(size_.y - 1 - y) * row, row);
    return img;
}

}  // namespace vantage::render
