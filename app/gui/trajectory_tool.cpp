#include "app/gui/trajectory_tool.h"

#include "app/gui/panel_widgets.h"
#include "app/gui/scene_mode.h"
#include "app/gui/terrain_mode.h"
#include "engine/error.h"
#include "engine/io/raster_io.h"
#include "engine/terrain_mesh.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace vantage::gui {

namespace {

std::string fmt(const char* f, double a, double b = 0.0) {
    char buf[160];
    std::snprintf(buf, sizeof buf, f, a, b);
    return buf;
}

}  // namespace

TrajectoryKind TrajectoryTool::kindOf(ViewMode& m) const {
    if (dynamic_cast<TerrainMode*>(&m)) return TrajectoryKind::Terrain;
    auto* s = dynamic_cast<SceneMode*>(&m);
    return s && s->dimension() == 2 ? TrajectoryKind::Scene2D : TrajectoryKind::Scene3D;
}

void TrajectoryTool::attach(ViewMode& mode) {
    mode_ = &mode;
    scene_ = dynamic_cast<SceneMode*>(&mode);
    terrain_ = dynamic_cast<TerrainMode*>(&mode);
    const TrajectoryKind kind = kindOf(mode);
    if (kind != recorder_.kind()) {
        recorder_.setKind(kind);  // another kind of view: its samples mean nothing here
    } else {
        recorder_.stopPlayback();
        recorder_.stopRecording();
    }
    terrainLayer_ = nullptr;
    fieldLayer_ = nullptr;
    render::LayerStack& layers = mode.layers();
    if (terrain_) {
        terrainLayer_ = &layers.add<render::CumulativeTerrainLayer>(terrain_->style());
        if (const TerrainModel* m = terrain_->model()) terrainLayer_->setTerrain(m->mesh, m->dem.field, m->range);
    } else {
        // Before the observer's marker (both opaque): the marker stays visible on the classes.
        fieldLayer_ = &layers.insertBefore<render::CumulativeFieldLayer>(layers.findKey("observer"));
    }
    render::SegmentsLayer::Options po;
    po.color = glm::vec4(0.95f, 0.2f, 0.55f, 1.0f);
    po.width = 2.5f;
    pathLayer_ = &layers.add<render::SegmentsLayer>("trajectory", "The observer's recorded or loaded path",
                                                    render::LayerPass::Translucent, po);
    pathSamples_ = ~std::size_t(0);
    sliceAxis_ = -1;
    clearAccumulation();
    uploadPath();
    status_.clear();
    error_.clear();
}

// ---- coordinates -------------------------------------------------------------------------------

glm::dvec3 TrajectoryTool::current() const {
    if (terrain_) {
        const TerrainModel* m = terrain_->model();
        if (!m) return glm::dvec3(0.0);
        const glm::ivec2 c = terrain_->observerCell();
        const glm::dvec2 xy = cellCentre(m->dem.info, c.x, c.y);
        return glm::dvec3(xy, terrain_->viewshedOptions().observerHeight);
    }
    if (scene_) {
        glm::dvec3 p = scene_->observer();
        if (scene_->dimension() == 2) p.z = 0.0;
        return p;
    }
    return glm::dvec3(0.0);
}

bool TrajectoryTool::moveTo(const glm::dvec3& p) {
    if (terrain_) {
        const TerrainModel* m = terrain_->model();
        if (!m) return false;
        glm::ivec2 cell;
        try {
            cell = cellOf(m->dem.info, m->dem.field.nx, m->dem.field.ny, p.x, p.y);
        } catch (const InputError& e) {
            status_ = e.what();
            return false;
        }
        ViewshedOptions& o = terrain_->viewshedOptions();
        const bool heightChanged = o.observerHeight != p.z;
        o.observerHeight = std::max(0.0, p.z);
        const glm::ivec2 before = terrain_->observerCell();
        if (!terrain_->moveObserverCell(cell)) {
            status_ = terrain_->observerStatus();
            return false;
        }
        if (cell == before && heightChanged) terrain_->post();
        return true;
    }
    if (scene_) {
        if (!scene_->moveObserver(p)) {
            status_ = scene_->observerStatus();
            return false;
        }
        return true;
    }
    return false;
}

// ---- the frame ---------------------------------------------------------------------------------

void TrajectoryTool::frame(ViewMode* mode, bool newResult, double now) {
    if (!mode || mode != mode_) return;
    if (newResult && accumulating_) accumulate();
    if (recorder_.recording()) recorder_.recordFrame(now, current());
    if (recorder_.playing()) {
        if (auto p = recorder_.playbackFrame(now)) moveTo(*p);
    }
    // The accumulation ends with the frame of the last move (applied after the playback or the
    // recording stopped).
    if (!busy() && !mode->stale()) accumulating_ = false;
    // The 3D slice moved: the classes are shown in its new plane.
    if (scene_ && scene_->dimension() == 3 && scene_->slice()) {
        const auto& so = scene_->slice()->options;
        if (so.axis != sliceAxis_ || so.fraction != sliceFraction_) uploadClasses();
    }
    if (recorder_.samples().size() != pathSamples_) uploadPath();  // (a still run moves no end)
    if (pathLayer_ && terrain_) pathLayer_->options.zScale = float(terrain_->exaggeration());
}

void TrajectoryTool::clearAccumulation() {
    terrainAcc_.reset();
    acc2_ = {};
    acc3_ = {};
    if (terrainLayer_) terrainLayer_->setClasses({}, 0, 0);
    if (fieldLayer_) fieldLayer_->clear();
}

int TrajectoryTool::accumulatedFrames() const {
    if (terrain_) return int(terrainAcc_.samples());
    if (scene_) return scene_->dimension() == 2 ? acc2_.samples() : acc3_.samples();
    return 0;
}

std::array<std::size_t, 3> TrajectoryTool::classCounts() const {
    if (terrain_) return terrainAcc_.classCounts();
    if (scene_) return scene_->dimension() == 2 ? acc2_.classCounts() : acc3_.classCounts();
    return {0, 0, 0};
}

void TrajectoryTool::accumulate() {
    if (terrain_) {
        const TerrainFrame* f = terrain_->frame();
        if (!f) return;
        terrainAcc_.add(f->viewshed);
    } else if (scene_) {
        const FrameResult* r = scene_->result();
        const SceneModel* m = scene_->model();
        if (!r || !m) return;
        if (scene_->dimension() == 2) {
            if (acc2_.samples() == 0 || acc2_.psiMin().grid.n != r->psi2.grid.n) acc2_.reset(r->psi2.grid);
            acc2_.add(r->psi2);
        } else {
            if (acc3_.samples() == 0 || acc3_.psiMin().grid.n != r->psi3.grid.n) acc3_.reset(r->psi3.grid);
            acc3_.add(r->psi3);
        }
    }
    uploadClasses();
}

void TrajectoryTool::uploadClasses() {
    if (terrainLayer_) {
        terrainLayer_->setClasses(terrainAcc_.classes(), terrainAcc_.nx(), terrainAcc_.ny());
        return;
    }
    if (!fieldLayer_ || !scene_ || !scene_->model()) return;
    const SceneModel& m = *scene_->model();
    if (scene_->dimension() == 2) {
        if (acc2_.samples() == 0) return fieldLayer_->clear();
        fieldLayer_->setGridClasses(acc2_.psiMin().grid, [&](std::size_t i) {
            return m.phi2.values.size() == acc2_.psiMin().values.size() && m.phi2[i] < 0.0f
                       ? kNoClass
                       : std::uint8_t(classifyTrajectory(acc2_.psiMin()[i], acc2_.psiMax()[i]));
        });
        return;
    }
    // 3D: the nodes of the grid plane nearest to the psi slice, drawn in the slice's plane.
    const render::PsiSliceLayer* slice = scene_->slice();
    if (acc3_.samples() == 0 || !slice) return fieldLayer_->clear();
    sliceAxis_ = slice->options.axis;
    sliceFraction_ = slice->options.fraction;
    const Grid3& g = acc3_.psiMin().grid;
    fieldLayer_->setSliceClasses(g, std::clamp(slice->options.axis, 0, 2), std::clamp(slice->options.fraction, 0.0f, 1.0f),
                                 glm::vec3(m.scene.domainMin), glm::vec3(m.scene.domainMax), [&](std::size_t idx) {
                                     return m.phi3.values.size() == g.count() && m.phi3[idx] < 0.0f
                                                ? kNoClass
                                                : std::uint8_t(classifyTrajectory(acc3_.psiMin()[idx], acc3_.psiMax()[idx]));
                                 });
}

void TrajectoryTool::uploadPath() {
    if (!pathLayer_) return;
    const Trajectory<3>& tr = recorder_.samples();
    pathSamples_ = tr.size();
    std::vector<glm::vec3> ends;
    auto world = [&](const glm::dvec3& p) -> glm::vec3 {
        if (terrain_) {
            const TerrainModel* m = terrain_->model();
            if (!m) return glm::vec3(0.0f);
            const Heightfield& f = m->dem.field;
            glm::dvec2 px = pixelOf(m->dem.info, p.x, p.y);  // (col, row), centres at + 0.5
            const int c = std::clamp(int(std::floor(px.x)), 0, f.nx - 1), r = std::clamp(int(std::floor(px.y)), 0, f.ny - 1);
            double ground = f.z[f.index(c, r)];
            if (!(ground == ground)) ground = m->range.x;
            return glm::vec3(float(px.x * f.cellX), float((double(f.ny) - px.y) * f.cellY), float(ground + p.z));
        }
        return glm::vec3(p);
    };
    for (std::size_t k = 1; k < tr.size(); ++k) {
        if (tr[k].position == tr[k - 1].position) continue;
        ends.push_back(world(tr[k - 1].position));
        ends.push_back(world(tr[k].position));
    }
    pathLayer_->upload(ends);
}

// ---- files and playing through -----------------------------------------------------------------

void TrajectoryTool::load(const std::string& path) {
    const double h = terrain_ ? terrain_->viewshedOptions().observerHeight : 0.0;
    if (!recorder_.load(path, h)) throw InputError(recorder_.error());
    file_ = path;
    uploadPath();
}

void TrajectoryTool::playThrough(const std::function<void()>& waitFrame, const std::string& file) {
    clearAccumulation();
    const Trajectory<3> samples = recorder_.samples();
    for (const TrajectorySample<3>& s : samples) {
        if (!moveTo(s.position)) {
            const std::string where = file.empty() ? "trajectory sample at t = " + fmt("%.9g", s.t)
                                                   : file + ":" + std::to_string(s.line);
            throw InputError(where + ": " + status_);
        }
        waitFrame();
        accumulate();
    }
    status_ = "played " + std::to_string(samples.size()) + " samples";
}

void TrajectoryTool::record(double now) {
    recorder_.stopPlayback();
    recorder_.startRecording(now);
    clearAccumulation();
    accumulating_ = true;
    status_.clear();
}

bool TrajectoryTool::play(double now) {
    recorder_.stopRecording();
    clearAccumulation();
    accumulating_ = recorder_.startPlayback(now);
    status_.clear();
    return accumulating_;
}

void TrajectoryTool::stop() {
    recorder_.stopRecording();
    recorder_.stopPlayback();
}

// ---- panel -------------------------------------------------------------------------------------

void TrajectoryTool::drawPanel() {
    if (!mode_ || !ImGui::CollapsingHeader("Trajectory", ImGuiTreeNodeFlags_DefaultOpen)) return;
    ImGui::PushID("trajectory");
    const double now = ImGui::GetTime();
    const Trajectory<3>& tr = recorder_.samples();
    if (recorder_.recording()) {
        if (ImGui::Button("Stop recording")) stop();
        ImGui::SameLine();
        ImGui::TextColored(kWarnColor, "recording: %zu samples, %.1f s", tr.size(),
                           tr.empty() ? 0.0 : tr.back().t);
    } else {
        ImGui::BeginDisabled(recorder_.playing());
        if (ImGui::Button("Record")) record(now);
        ImGui::EndDisabled();
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Then drag the observer: every frame is a sample");
        ImGui::SameLine();
        if (recorder_.playing()) {
            if (ImGui::Button("Stop")) stop();
        } else {
            ImGui::BeginDisabled(tr.empty());
            if (ImGui::Button("Play")) play(now);
            ImGui::EndDisabled();
        }
        ImGui::SameLine();
        if (recorder_.playing())
            ImGui::Text("%.2f / %.2f s", recorder_.playbackTime() - tr.front().t, recorder_.duration());
        else
            ImGui::Text("%zu samples, %.2f s", tr.size(), recorder_.duration());
    }
    float speed = float(recorder_.speed);
    ImGui::SetNextItemWidth(150.0f);
    if (ImGui::SliderFloat("speed", &speed, 0.1f, 10.0f, "%.2f x", ImGuiSliderFlags_Logarithmic))
        recorder_.speed = double(std::max(speed, 0.01f));
    ImGui::SameLine();
    ImGui::Checkbox("loop", &recorder_.loop);
    ImGui::SetNextItemWidth(-110.0f);
    ImGui::InputTextWithHint("##trajfile", "trajectory.txt", &file_);
    ImGui::SameLine();
    ImGui::BeginDisabled(tr.empty() || recorder_.recording());
    if (ImGui::Button("Save")) {
        if (recorder_.save(file_)) status_ = "saved " + file_ + " (" + std::to_string(tr.size()) + " samples)", error_.clear();
        else error_ = recorder_.error();
    }
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(recorder_.recording() || recorder_.playing());
    if (ImGui::Button("Load")) {
        try {
            load(file_);
            status_ = "loaded " + file_ + " (" + std::to_string(recorder_.samples().size()) + " samples)";
            error_.clear();
        } catch (const std::exception& e) {
            error_ = e.what();
        }
    }
    ImGui::EndDisabled();
    const int frames = accumulatedFrames();
    if (frames > 0) {
        const auto n = classCounts();
        const double total = double(std::max<std::size_t>(n[0] + n[1] + n[2], 1));
        ImGui::Text("cumulative over %d frames (%s):", frames, terrain_ ? "valid cells" : "nodes");
        ImGui::TextColored(ImVec4(0.75f, 0.65f, 1.0f, 1.0f), "hidden %.1f %%", 100.0 * double(n[0]) / total);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("hidden for all time");
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.3f, 1.0f), "some %.1f %%", 100.0 * double(n[1]) / total);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("visible at some time");
        ImGui::SameLine();
        ImGui::TextColored(ImVec4(0.4f, 0.9f, 0.45f, 1.0f), "always %.1f %%", 100.0 * double(n[2]) / total);
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("visible for all time");
        if (ImGui::SmallButton("clear cumulative")) clearAccumulation();
    }
    if (!status_.empty()) wrappedColored(kDimColor, status_);
    if (!error_.empty()) wrappedColored(kErrorColor, error_);
    wrappedColored(kDimColor, terrain_ ? "file: t X Y height (georeferenced, height above the ground); "
                                         "`vantage viewshed DEM --trajectory FILE` counts the same frames"
                                       : "file: t x y [z], one line per frame");
    ImGui::PopID();
}

}  // namespace vantage::gui
