#include "app/render/mesh_layer.h"

#include "app/render/field_texture.h"

#include <cmath>

namespace vantage::render {

MeshLayer::MeshLayer()
    : vao_(makeVertexArray()), positions_(makeBuffer()), normals_(makeBuffer()), indices_(makeBuffer()) {
    bindMeshAttributes(vao_.id(), positions_.id(), normals_.id(), indices_.id());
}

void MeshLayer::upload(const MeshBuffers& mesh) {
    positionBytes_ = uploadBuffer(GL_ARRAY_BUFFER, positions_.id(), mesh.positions.data(),
                                  mesh.positions.size() * sizeof(float), positionBytes_);
    normalBytes_ = uploadBuffer(GL_ARRAY_BUFFER, normals_.id(), mesh.normals.data(),
                                mesh.normals.size() * sizeof(float), normalBytes_);
    glBindVertexArray(vao_.id());
    indexBytes_ = uploadBuffer(GL_ELEMENT_ARRAY_BUFFER, indices_.id(), mesh.indices.data(),
                               mesh.indices.size() * sizeof(std::uint32_t), indexBytes_);
    glBindVertexArray(0);
    indexCount_ = mesh.indices.size();
}

void setLightingUniforms(const ShaderProgram& p, const MeshStyle& style, const ViewContext& ctx) {
    p.set("uColor", style.color);
    p.set("uColorLow", style.colorLow);
    p.set("uHeightRange", style.heightRange);
    p.set("uEye", ctx.eye);
    p.set("uLightDir", ctx.lightDir);
    p.set("uSpecular", style.specular);
    bool tint = style.visibilityTint && ctx.psi && !ctx.psi->empty() && ctx.psi->target() == GL_TEXTURE_3D;
    p.set("uVisibilityTint", tint);
    p.set("uPsi", kUnitPsi);
    if (tint) {
        ctx.psi->bind(kUnitPsi);
        p.set("uPsiScale", ctx.psi->scale());
        p.set("uPsiOffset", ctx.psi->offset());
        p.set("uProbe", style.probe);
        p.set("uSeenColor", style.seenColor);
    }
}

void MeshLayer::draw(const ViewContext& ctx) const {
    if (indexCount_ == 0) return;
    const ShaderProgram& p = style_.simple ? ctx.programs->translucent : ctx.programs->surface;
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uModel", model_);
    p.set("uAlpha", style_.alpha);
    if (style_.simple) {
        p.set("uColor", style_.color);
        p.set("uLightDir", ctx.lightDir);
    } else {
        setLightingUniforms(p, style_, ctx);
    }
    drawGeometry();
}

void MeshLayer::drawGeometry() const {
    if (indexCount_ == 0) return;
    glBindVertexArray(vao_.id());
    glDrawElements(GL_TRIANGLES, GLsizei(indexCount_), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

namespace {

// (push_back rather than insert({...}): GCC 12 warns falsely about the latter, -Wstringop-overflow.)
void push3(std::vector<float>& v, float a, float b, float c) {
    v.push_back(a);
    v.push_back(b);
    v.push_back(c);
}
void pushTriangle(std::vector<std::uint32_t>& v, std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    v.push_back(a);
    v.push_back(b);
    v.push_back(c);
}

}  // namespace

MeshBuffers unitSphere(int slices, int stacks) {
    MeshBuffers m;
    const double pi = 3.14159265358979323846;
    for (int j = 0; j <= stacks; ++j) {
        double theta = pi * j / stacks;  // from +z down
        for (int i = 0; i <= slices; ++i) {
            double phi = 2.0 * pi * i / slices;
            float x = float(std::sin(theta) * std::cos(phi)), y = float(std::sin(theta) * std::sin(phi)),
                  z = float(std::cos(theta));
            push3(m.positions, x, y, z);
            push3(m.normals, x, y, z);
        }
    }
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i) {
            std::uint32_t a = std::uint32_t(j * (slices + 1) + i), b = a + 1;
            std::uint32_t c = a + std::uint32_t(slices + 1), d = c + 1;
            pushTriangle(m.indices, a, c, b);
            pushTriangle(m.indices, b, c, d);
        }
    return m;
}

MeshBuffers unitDisc(int segments) {
    MeshBuffers m;
    const double pi = 3.14159265358979323846;
    push3(m.positions, 0.0f, 0.0f, 0.0f);
    push3(m.normals, 0.0f, 0.0f, 1.0f);
    for (int i = 0; i < segments; ++i) {
        double a = 2.0 * pi * i / segments;
        push3(m.positions, float(std::cos(a)), float(std::sin(a)), 0.0f);
        push3(m.normals, 0.0f, 0.0f, 1.0f);
    }
    for (int i = 0; i < segments; ++i)
        pushTriangle(m.indices, 0u, std::uint32_t(1 + i), std::uint32_t(1 + (i + 1) % segments));
    return m;
}

}  // namespace vantage::render
