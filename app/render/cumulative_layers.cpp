#include "app/render/cumulative_layers.h"

#include <imgui.h>

#include <cmath>

#include <string>
#include <utility>

namespace vantage::render {

namespace {

constexpr int kUnitClasses = 10;  // (terrain_layer.cpp uses 8 and 9)

void uploadClasses(GLuint tex, const std::vector<std::uint8_t>& classes, int w, int h) {
    glBindTexture(GL_TEXTURE_2D, tex);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_R8UI, w, h, 0, GL_RED_INTEGER, GL_UNSIGNED_BYTE, classes.data());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glBindTexture(GL_TEXTURE_2D, 0);
}

void setColors(const ShaderProgram& p, const std::array<glm::vec3, 3>& colors = kCumulativeColors) {
    for (int c = 0; c < 3; ++c) p.set(("uClassColor[" + std::to_string(c) + "]").c_str(), colors[std::size_t(c)]);
}

// Drawn over a surface already in the depth buffer (the terrain, the slice, the 2D field): the
// same depth passes, pulled a little toward the eye.
struct OverlayState {
    OverlayState() {
        glDepthFunc(GL_LEQUAL);
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(-1.0f, -4.0f);
    }
    ~OverlayState() {
        glDisable(GL_POLYGON_OFFSET_FILL);
        glDepthFunc(GL_LESS);
    }
};

void legend(const FieldClassStyle& style = {}) {
    for (int c = 0; c < 3; ++c) {
        const std::string& label = style.labels[std::size_t(c)];
        if (label.empty()) continue;
        const glm::vec3 k = style.colors[std::size_t(c)];
        ImGui::ColorButton(label.c_str(), ImVec4(k.r, k.g, k.b, 1.0f), ImGuiColorEditFlags_NoTooltip, ImVec2(12, 12));
        ImGui::SameLine();
        ImGui::TextUnformatted(label.c_str());
    }
}

}  // namespace

// ---- terrain -----------------------------------------------------------------------------------

CumulativeTerrainLayer::CumulativeTerrainLayer(const TerrainStyle& style)
    : style_(style),
      program_(ShaderProgram::fromEmbedded("terrain.vert", "cumulative_terrain.frag")),
      vao_(makeVertexArray()),
      positions_(makeBuffer()),
      normals_(makeBuffer()),
      indices_(makeBuffer()),
      classes_(makeTexture()) {
    bindMeshAttributes(vao_.id(), positions_.id(), normals_.id(), indices_.id());
}

void CumulativeTerrainLayer::setTerrain(const TerrainMesh& t, const Heightfield& f, glm::dvec2 range) {
    const MeshBuffers& m = t.mesh;
    glBindBuffer(GL_ARRAY_BUFFER, positions_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.positions.size() * sizeof(float)), m.positions.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, normals_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(m.normals.size() * sizeof(float)), m.normals.data(), GL_STATIC_DRAW);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindVertexArray(vao_.id());
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(m.indices.size() * sizeof(std::uint32_t)), m.indices.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    indexCount_ = m.indices.size();
    cells_ = {f.nx, f.ny};
    cellSize_ = glm::vec2(float(f.cellX), float(f.cellY));
    heightRange_ = glm::vec2(range);
    haveClasses_ = false;
}

void CumulativeTerrainLayer::setClasses(const std::vector<std::uint8_t>& classes, int nx, int ny) {
    if (classes.empty() || nx != cells_.x || ny != cells_.y || classes.size() != std::size_t(nx) * std::size_t(ny)) {
        haveClasses_ = false;
        return;
    }
    uploadClasses(classes_.id(), classes, nx, ny);
    haveClasses_ = true;
}

void CumulativeTerrainLayer::draw(const ViewContext& ctx) {
    const ShaderProgram& p = program_;
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uExaggeration", float(style_.exaggeration));
    p.set("uPass", 0);
    p.set("uLift", 0.0f);
    p.set("uEye", ctx.eye);
    glUniform2i(p.location("uCells"), cells_.x, cells_.y);
    p.set("uCellSize", cellSize_);
    p.set("uHeightRange", heightRange_);
    p.set("uAlpha", options.alpha);
    p.set("uMix", options.mix);
    setColors(p);
    glActiveTexture(GL_TEXTURE0 + kUnitClasses);
    glBindTexture(GL_TEXTURE_2D, classes_.id());
    p.set("uClasses", kUnitClasses);
    p.set("uState", kUnitClasses);  // terrain_shade.glsl's samplers, unused here: a unit of their type
    glActiveTexture(GL_TEXTURE0);
    OverlayState overlay;
    glBindVertexArray(vao_.id());
    glDrawElements(GL_TRIANGLES, GLsizei(indexCount_), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

void CumulativeTerrainLayer::drawOptions() {
    legend();
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderFloat("##cumalpha", &options.alpha, 0.1f, 1.0f, "opacity %.2f");
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderFloat("##cummix", &options.mix, 0.2f, 1.0f, "class colour %.2f");
}

// ---- scene -------------------------------------------------------------------------------------

CumulativeFieldLayer::CumulativeFieldLayer(FieldClassStyle style)
    : style_(std::move(style)),
      program_(ShaderProgram::fromEmbedded("cumulative_quad.vert", "cumulative_quad.frag")),
      vao_(makeVertexArray()),
      vbo_(makeBuffer()),
      classes_(makeTexture()) {
    glBindVertexArray(vao_.id());
    glBindBuffer(GL_ARRAY_BUFFER, vbo_.id());
    glBufferData(GL_ARRAY_BUFFER, GLsizeiptr(18 * sizeof(float)), nullptr, GL_DYNAMIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float), nullptr);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void CumulativeFieldLayer::setClasses(const std::vector<std::uint8_t>& classes, glm::ivec2 size, glm::ivec2 axes,
                                      glm::vec3 origin, glm::vec3 spacing, const std::array<glm::vec3, 4>& c) {
    if (classes.size() != std::size_t(size.x) * std::size_t(size.y) || size.x < 1 || size.y < 1) {
        haveClasses_ = false;
        return;
    }
    uploadClasses(classes_.id(), classes, size.x, size.y);
    const float v[18] = {c[0].x, c[0].y, c[0].z, c[1].x, c[1].y, c[1].z, c[2].x, c[2].y, c[2].z,
                         c[0].x, c[0].y, c[0].z, c[2].x, c[2].y, c[2].z, c[3].x, c[3].y, c[3].z};
    glBindBuffer(GL_ARRAY_BUFFER, vbo_.id());
    glBufferSubData(GL_ARRAY_BUFFER, 0, sizeof v, v);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    size_ = size;
    axes_ = axes;
    origin_ = origin;
    spacing_ = spacing;
    haveClasses_ = true;
}

void CumulativeFieldLayer::setGridClasses(const Grid2& g, const std::function<std::uint8_t(std::size_t)>& classOf) {
    std::vector<std::uint8_t> c(g.count());
    for (std::size_t i = 0; i < c.size(); ++i) c[i] = classOf(i);
    const glm::vec3 lo(float(g.origin.x), float(g.origin.y), 0.0f);
    const glm::vec3 hi(float(g.maxCorner().x), float(g.maxCorner().y), 0.0f);
    setClasses(c, g.n, {0, 1}, lo, glm::vec3(glm::vec2(g.spacing), 1.0f),
               {lo, glm::vec3(hi.x, lo.y, 0.0f), hi, glm::vec3(lo.x, hi.y, 0.0f)});
}

void CumulativeFieldLayer::setSliceClasses(const Grid3& g, int a, float fraction, glm::vec3 lo, glm::vec3 hi,
                                           const std::function<std::uint8_t(std::size_t)>& classOf) {
    const int s = a == 0 ? 1 : 0, t = a == 2 ? 1 : 2;
    const int plane = int(std::lround(double(fraction) * double(g.n[a] - 1)));
    std::vector<std::uint8_t> c(std::size_t(g.n[s]) * std::size_t(g.n[t]));
    for (int j = 0; j < g.n[t]; ++j)
        for (int i = 0; i < g.n[s]; ++i) {
            glm::ivec3 node(0);
            node[a] = plane;
            node[s] = i;
            node[t] = j;
            c[std::size_t(i) + std::size_t(g.n[s]) * std::size_t(j)] = classOf(g.index(node));
        }
    const float at = lo[a] + fraction * (hi[a] - lo[a]);
    auto corner = [&](float u, float v) {
        glm::vec3 p;
        p[a] = at;
        p[s] = u;
        p[t] = v;
        return p;
    };
    setClasses(c, {g.n[s], g.n[t]}, {s, t}, glm::vec3(g.origin), glm::vec3(g.spacing),
               {corner(lo[s], lo[t]), corner(hi[s], lo[t]), corner(hi[s], hi[t]), corner(lo[s], hi[t])});
}

void CumulativeFieldLayer::draw(const ViewContext& ctx) {
    const ShaderProgram& p = program_;
    p.use();
    p.set("uViewProj", ctx.viewProj);
    p.set("uOrigin", origin_);
    p.set("uSpacing", spacing_);
    glUniform2i(p.location("uAxes"), axes_.x, axes_.y);
    glUniform2i(p.location("uSize"), size_.x, size_.y);
    p.set("uAlpha", options.alpha);
    setColors(p, style_.colors);
    glActiveTexture(GL_TEXTURE0 + kUnitClasses);
    glBindTexture(GL_TEXTURE_2D, classes_.id());
    p.set("uClasses", kUnitClasses);
    glActiveTexture(GL_TEXTURE0);
    OverlayState overlay;
    glBindVertexArray(vao_.id());
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glBindVertexArray(0);
}

void CumulativeFieldLayer::drawOptions() {
    legend(style_);
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::SliderFloat("##cumfalpha", &options.alpha, 0.1f, 1.0f, "opacity %.2f");
}

}  // namespace vantage::render
