#include "app/gui/panel.h"

#include "app/render/colormap.h"
#include "engine/visibility.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace vantage::gui {

namespace {

const ImVec4 kErrorColor(1.0f, 0.42f, 0.38f, 1.0f);
const ImVec4 kWarnColor(1.0f, 0.78f, 0.3f, 1.0f);
const ImVec4 kDimColor(0.65f, 0.67f, 0.7f, 1.0f);

void wrappedColored(const ImVec4& c, const std::string& text) {
    ImGui::PushStyleColor(ImGuiCol_Text, c);
    ImGui::TextWrapped("%s", text.c_str());
    ImGui::PopStyleColor();
}

void fileField(PanelActions& act, std::string& path) {
    ImGui::SetNextItemWidth(-60.0f);
    bool enter = ImGui::InputTextWithHint("##file", "scene.json or DEM (.tif .hgt .asc .png)", &path,
                                          ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    if ((ImGui::Button("Open") || enter) && !path.empty()) act.openFile = path;
    ImGui::TextColored(kDimColor, "or drop a scene or raster file on the window");
    if (ImGui::Button("3D city")) act.loadDefault3D = true;
    ImGui::SameLine();
    if (ImGui::Button("2D")) act.loadDefault2D = true;
    ImGui::SameLine();
    if (ImGui::Button("Terrain")) act.loadDefaultTerrain = true;
    ImGui::SameLine();
    if (ImGui::Button("City DSM")) act.loadDefaultCity = true;
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("The default city surface model (300 x 300 cells of 1 m)");
}

void terrainSections(const PanelInfo& info, const PanelEdit& edit, PanelActions& act, std::string& path, int* cell,
                     bool& editingCell) {
    const TerrainModel& t = *info.terrain;
    const Heightfield& f = t.dem.field;
    if (ImGui::CollapsingHeader("Terrain", ImGuiTreeNodeFlags_DefaultOpen)) {
        ImGui::TextWrapped("%s", t.source.c_str());
        ImGui::Text("%d x %d cells of %.4g x %.4g m", f.nx, f.ny, f.cellX, f.cellY);
        ImGui::Text("heights %.1f .. %.1f m, %zu valid cells", t.range.x, t.range.y, t.validCells);
        ImGui::Text("mesh: %zu triangles (%zu walls), stride %d", t.mesh.mesh.triangleCount(), t.mesh.wallTriangles,
                    t.mesh.stride);
        if (t.mesh.stride > 1) wrappedColored(kDimColor, "display mesh decimated; the viewshed uses every cell");
        fileField(act, path);
        if (info.loading) ImGui::TextColored(kWarnColor, "loading %s ... %.1f s", info.loadingWhat.c_str(), info.loadingMs / 1000.0);
        if (!info.sceneError.empty()) wrappedColored(kErrorColor, info.sceneError);
        float e = float(edit.settings->terrain.exaggeration);
        if (ImGui::SliderFloat("exaggeration", &e, 0.1f, 50.0f, "%.2f x", ImGuiSliderFlags_Logarithmic)) act.exaggeration = e;
        ImGui::SameLine();
        if (ImGui::SmallButton("auto")) act.exaggeration = t.suggestedExaggeration;
    }
    if (ImGui::CollapsingHeader("Viewshed", ImGuiTreeNodeFlags_DefaultOpen)) {
        ViewshedOptions& o = *edit.viewshed;
        if (!editingCell) {
            cell[0] = info.observerCell.x;
            cell[1] = info.observerCell.y;
        }
        ImGui::InputInt2("observer cell", cell);
        editingCell = ImGui::IsItemActive();
        if (ImGui::IsItemDeactivatedAfterEdit()) act.observerCell = glm::ivec2(cell[0], cell[1]);
        const float ground = f.z[f.index(info.observerCell.x, info.observerCell.y)];
        ImGui::Text("ground %.1f m, eye %.1f m", double(ground), double(ground) + o.observerHeight);
        auto number = [&](const char* label, double& v, double lo, double hi, const char* fmt) {
            float x = float(v);
            if (ImGui::DragFloat(label, &x, float(std::max(0.1, 0.005 * (hi - lo))), float(lo), float(hi), fmt)) {
                v = double(x);
                act.viewshedChanged = true;
            }
        };
        number("observer height", o.observerHeight, 0.0, 500.0, "%.1f m");
        number("target height", o.targetHeight, 0.0, 500.0, "%.1f m");
        number("max distance", o.maxDistance, 0.0, 200000.0, o.maxDistance > 0 ? "%.0f m" : "unlimited");
        bool curvature = o.curvatureCoefficient != 0.0;
        if (ImGui::Checkbox("earth curvature", &curvature)) {
            o.curvatureCoefficient = curvature ? 0.85714 : 0.0;
            act.viewshedChanged = true;
        }
        ImGui::SameLine();
        int method = o.method == ViewshedMethod::Exact ? 1 : 0;
        ImGui::SetNextItemWidth(100.0f);
        if (ImGui::Combo("method", &method, "sweep\0exact\0\0")) {
            o.method = method == 1 ? ViewshedMethod::Exact : ViewshedMethod::Sweep;
            act.viewshedChanged = true;
        }
        if (o.method == ViewshedMethod::Sweep) {
            ImGui::SetNextItemWidth(-1.0f);
            if (ImGui::SliderInt("##lines", &o.sweepLines, 1, 4, "%d grid line(s) exact per step")) {
                o.sweepLines = std::clamp(o.sweepLines, 1, 64);
                act.viewshedChanged = true;
            }
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("Grid lines crossed exactly before the swept slope is interpolated: more lines, "
                                  "fewer wrong cells, a slower sweep (1 is vectorised)");
        }
        if (info.terrainFrame) {
            const Viewshed& v = info.terrainFrame->viewshed;
            ImGui::Text("visible: %zu cells (%.1f %% of the valid ones)", v.visibleCount,
                        100.0 * double(v.visibleCount) / double(std::max<std::size_t>(t.validCells, 1)));
            ImGui::Text("solved in %.1f ms", info.terrainFrame->solveMs);
        }
        if (info.stale) {
            char overlay[64];
            std::snprintf(overlay, sizeof overlay, "solving... %.0f ms", info.solvingMs);
            float frac = info.expectedMs > 0.0 ? float(std::min(0.95, info.solvingMs / info.expectedMs)) : 0.5f;
            ImGui::ProgressBar(frac, ImVec2(-1.0f, 0.0f), overlay);
        }
        if (!info.observerStatus.empty()) wrappedColored(kWarnColor, info.observerStatus);
        if (!info.engineError.empty()) wrappedColored(kErrorColor, info.engineError);
        wrappedColored(kDimColor, "drag the orange marker over the terrain; arrows/WASD move it one mesh cell "
                                  "(shift x10), PgUp/PgDn the eye height 1 m (shift 10 m)");
    }
    if (ImGui::CollapsingHeader("Layers", ImGuiTreeNodeFlags_DefaultOpen)) {
        render::TerrainStyle& s = edit.settings->terrain;
        ImGui::Checkbox("tint visible / hidden", &s.tint);
        ImGui::Checkbox("shadow surface", &s.shadowSurface);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("The lowest visible altitude above each hidden cell (gdal_viewshed's DEM mode), translucent");
        ImGui::SameLine();
        ImGui::SetNextItemWidth(-1.0f);
        ImGui::SliderFloat("##alpha", &s.shadowAlpha, 0.05f, 1.0f, "opacity %.2f");
        ImGui::SetNextItemWidth(-1.0f);
        ImGui::SliderFloat("##depth", &s.shadowMaxDepth, 1.0f, 2000.0f, "up to %.0f m above ground",
                           ImGuiSliderFlags_Logarithmic);
        if (ImGui::IsItemHovered())
            ImGui::SetTooltip("The shadow surface is drawn where it is at most this high above the ground, fading out");
        ImGui::Checkbox("observer", &edit.settings->observer);
    }
}

void sceneSection(const PanelInfo& info, PanelActions& act, std::string& path, glm::ivec3& resolution) {
    if (!ImGui::CollapsingHeader("Scene", ImGuiTreeNodeFlags_DefaultOpen)) return;
    const SceneModel* m = info.model;
    if (m) {
        const Scene& s = m->scene;
        ImGui::Text("%s", s.source.c_str());
        if (!s.description.empty()) wrappedColored(kDimColor, s.description);
        if (m->dimension == 3)
            ImGui::Text("3D, %d x %d x %d nodes, h = %.4g", m->phi3.grid.n.x, m->phi3.grid.n.y, m->phi3.grid.n.z,
                        m->phi3.grid.minSpacing());
        else
            ImGui::Text("2D, %d x %d nodes, h = %.4g", m->phi2.grid.n.x, m->phi2.grid.n.y, m->phi2.grid.minSpacing());
        ImGui::Text("%zu occluders", s.occluderCount());
        if (m->dimension == 3)
            ImGui::Text("mesh: %zu occluder, %zu shadow triangles", info.occluderTriangles, info.shadowTriangles);
        ImGui::Text("scene built in %.0f ms", m->buildMs);
    } else {
        ImGui::TextUnformatted("no scene yet");
    }
    fileField(act, path);
    if (info.loading) ImGui::TextColored(kWarnColor, "building %s ... %.1f s", info.loadingWhat.c_str(), info.loadingMs / 1000.0);
    if (!info.sceneError.empty()) wrappedColored(kErrorColor, info.sceneError);

    if (m) {
        int dim = m->dimension;
        ImGui::SetNextItemWidth(-80.0f);
        if (dim == 3) ImGui::InputInt3("##res", &resolution.x);
        else ImGui::InputInt2("##res", &resolution.x);
        ImGui::SameLine();
        if (ImGui::Button("Resolve")) {
            glm::ivec3 r = resolution;
            if (dim == 2) r.z = 1;
            act.resolution = r;
        }
        if (ImGui::IsItemHovered()) ImGui::SetTooltip("Rebuild the scene on this grid (nodes per axis)");
    }
}

void visibilitySection(const PanelInfo& info, const PanelEdit& edit, PanelActions& act) {
    if (!ImGui::CollapsingHeader("Visibility", ImGuiTreeNodeFlags_DefaultOpen)) return;
    int method = edit.request->method == VisibilityMethod::Pde ? 1 : 0;
    if (ImGui::Combo("method", &method, "sweep (Alg. 2.1)\0pde (Alg. 2.4)\0\0")) {
        edit.request->method = method == 1 ? VisibilityMethod::Pde : VisibilityMethod::Sweep;
        act.requestChanged = true;
    }
    if (info.result) ImGui::Text("hidden: %.1f %% of the nodes (psi < 0)", 100.0 * info.result->hiddenFraction);
}

void observerSection(const PanelInfo& info, const PanelEdit& edit, PanelActions& act, float* buf, bool& editing) {
    if (!ImGui::CollapsingHeader("Observer", ImGuiTreeNodeFlags_DefaultOpen)) return;
    int dim = info.model ? info.model->dimension : 3;
    if (!editing)
        for (int a = 0; a < 3; ++a) buf[a] = float(info.observer[a]);
    bool changed = dim == 3 ? ImGui::InputFloat3("x_o", buf, "%.4f") : ImGui::InputFloat2("x_o", buf, "%.4f");
    (void)changed;
    editing = ImGui::IsItemActive();
    if (ImGui::IsItemDeactivatedAfterEdit()) {
        glm::dvec3 p(buf[0], buf[1], dim == 3 ? buf[2] : 0.0f);
        act.observer = p;
    }
    if (dim == 3 && edit.dragMode) {
        int mode = *edit.dragMode == DragMode::Surface ? 1 : 0;
        ImGui::TextUnformatted("drag:");
        ImGui::SameLine();
        if (ImGui::RadioButton("facing camera", mode == 0)) *edit.dragMode = DragMode::CameraPlane;
        ImGui::SameLine();
        if (ImGui::RadioButton("along surface", mode == 1)) *edit.dragMode = DragMode::Surface;
    }
    if (info.stale) {
        char overlay[64];
        std::snprintf(overlay, sizeof overlay, "solving... %.0f ms", info.solvingMs);
        float frac = info.expectedMs > 0.0 ? float(std::min(0.95, info.solvingMs / info.expectedMs)) : 0.5f;
        ImGui::ProgressBar(frac, ImVec2(-1.0f, 0.0f), overlay);
    }
    if (!info.observerStatus.empty()) wrappedColored(kWarnColor, info.observerStatus);
    if (!info.engineError.empty()) wrappedColored(kErrorColor, info.engineError);
    wrappedColored(kDimColor, dim == 3 ? "drag the green sphere; arrows/WASD move, PgUp/PgDn height, shift x10"
                                       : "drag the green disc; arrows/WASD move, shift x10");
}

void layersSection(const PanelInfo& info, const PanelEdit& edit) {
    if (!ImGui::CollapsingHeader("Layers", ImGuiTreeNodeFlags_DefaultOpen)) return;
    render::RenderSettings& s = *edit.settings;
    int dim = info.model ? info.model->dimension : 3;
    if (dim == 3) {
        ImGui::Checkbox("occluders {phi = 0}", &s.occluders);
        ImGui::SameLine();
        ImGui::Checkbox("tint seen", &s.visibilityTint);
        ImGui::Checkbox("shadow boundary {psi = 0}", &s.shadowSurface);
        if (edit.fullShadowDetail) {
            ImGui::SameLine();
            ImGui::Checkbox("full grid", edit.fullShadowDetail);
            if (ImGui::IsItemHovered())
                ImGui::SetTooltip("Mesh the shadow boundary on every grid node (default: a coarser subgrid on fine\n"
                                  "grids, which keeps software-rendered frames fast; pictures from `vantage render`\n"
                                  "always use the full grid)");
        }
        ImGui::SliderFloat("opacity", &s.shadowAlpha, 0.05f, 1.0f, "%.2f");
        ImGui::Checkbox("slice through psi", &s.slice);
        ImGui::SameLine();
        ImGui::RadioButton("x", &s.sliceAxis, 0);
        ImGui::SameLine();
        ImGui::RadioButton("y", &s.sliceAxis, 1);
        ImGui::SameLine();
        ImGui::RadioButton("z", &s.sliceAxis, 2);
        ImGui::SliderFloat("slice at", &s.sliceFraction, 0.0f, 1.0f, "%.3f");
        ImGui::Checkbox("observer", &s.observer);
        ImGui::SameLine();
        ImGui::Checkbox("domain box", &s.domainBox);
        ImGui::SameLine();
        ImGui::Checkbox("colour bar", &s.colorBar);
    } else {
        ImGui::Checkbox("field", &s.field2D);
        ImGui::SameLine();
        ImGui::SetNextItemWidth(90.0f);
        ImGui::Combo("##field", &s.field2DMode, "psi\0phi\0none\0\0");
        ImGui::SameLine();
        ImGui::Checkbox("tint visible", &s.tint2D);
        ImGui::Checkbox("occluder outlines", &s.outlines);
        ImGui::SameLine();
        ImGui::Checkbox("psi = 0", &s.contours);
        ImGui::Checkbox("observer", &s.observer);
        ImGui::SameLine();
        ImGui::Checkbox("colour bar", &s.colorBar);
    }
}

void colormapSection(const PanelInfo& info, const PanelEdit& edit) {
    if (!ImGui::CollapsingHeader("Colour map")) return;
    render::RenderSettings& s = *edit.settings;
    std::vector<std::string_view> names = colormapNames();
    int current = int(s.colormap);
    std::string preview(colormapName(s.colormap));
    if (ImGui::BeginCombo("map", preview.c_str())) {
        for (int i = 0; i < int(names.size()); ++i) {
            std::string n(names[std::size_t(i)]);
            if (ImGui::Selectable(n.c_str(), i == current)) s.colormap = Colormap(i);
        }
        ImGui::EndCombo();
    }
    ImGui::Checkbox("auto range", &s.autoRange);
    if (s.autoRange) s.range = info.range;
    ImGui::BeginDisabled(s.autoRange);
    ImGui::DragFloat2("range", &s.range.x, 0.001f, -10.0f, 10.0f, "%.4f");
    ImGui::EndDisabled();
}

void timingsSection(const PanelInfo& info) {
    if (!ImGui::CollapsingHeader("Timings", ImGuiTreeNodeFlags_DefaultOpen) || !info.history) return;
    const TimingHistory& h = *info.history;
    if (ImGui::BeginTable("timings", 3, ImGuiTableFlags_SizingStretchProp | ImGuiTableFlags_RowBg)) {
        ImGui::TableSetupColumn("stage");
        ImGui::TableSetupColumn("last ms");
        ImGui::TableSetupColumn("mean ms");
        ImGui::TableHeadersRow();
        for (Stage st : {Stage::Solve, Stage::Contours, Stage::Meshing, Stage::Engine, Stage::Upload, Stage::Render,
                         Stage::Frame}) {
            ImGui::TableNextRow();
            ImGui::TableNextColumn();
            ImGui::TextUnformatted(stageName(st));
            ImGui::TableNextColumn();
            ImGui::Text("%.2f", h.last(st));
            ImGui::TableNextColumn();
            ImGui::Text("%.2f", h.mean(st));
        }
        ImGui::EndTable();
    }
    ImGui::Text("%.1f fps (frames drawn per second; idle: at most 20)", double(ImGui::GetIO().Framerate));
    std::vector<float> eng = h.series(Stage::Engine), fr = h.series(Stage::Frame);
    float top = 1.0f;
    for (float v : eng) top = std::max(top, v);
    for (float v : fr) top = std::max(top, v);
    char overlay[64];
    std::snprintf(overlay, sizeof overlay, "engine %.1f ms", h.last(Stage::Engine));
    ImGui::PlotLines("##engine", eng.data(), int(eng.size()), 0, overlay, 0.0f, top, ImVec2(-1.0f, 48.0f));
    std::snprintf(overlay, sizeof overlay, "frame %.1f ms", h.last(Stage::Frame));
    ImGui::PlotLines("##frame", fr.data(), int(fr.size()), 0, overlay, 0.0f, top, ImVec2(-1.0f, 48.0f));
    if (!info.glRenderer.empty()) ImGui::TextColored(kDimColor, "%s", info.glRenderer.c_str());
}

void screenshotSection(const PanelInfo& info, const PanelEdit& edit, PanelActions& act) {
    if (!ImGui::CollapsingHeader("Screenshot", ImGuiTreeNodeFlags_DefaultOpen)) return;
    ScreenshotSettings& s = *edit.screenshot;
    if (ImGui::Button("Screenshot (F12)")) act.screenshot = true;
    ImGui::SameLine();
    ImGui::Checkbox("transparent", &s.transparent);
    int scaleIndex = s.scale >= 4 ? 2 : s.scale >= 2 ? 1 : 0;
    ImGui::SetNextItemWidth(70.0f);
    if (ImGui::Combo("scale", &scaleIndex, "1x\0" "2x\0" "4x\0\0")) s.scale = scaleIndex == 2 ? 4 : scaleIndex == 1 ? 2 : 1;
    ImGui::SameLine();
    ImGui::Checkbox("include UI", &s.includeUi);
    if (!info.screenshotStatus.empty()) wrappedColored(kDimColor, info.screenshotStatus);
}

}  // namespace

float Panel::width(float windowWidth) { return std::min(360.0f, 0.45f * windowWidth); }

PanelActions Panel::draw(const PanelInfo& info, const PanelEdit& edit) {
    PanelActions act;
    if (info.model != resolutionFor_) {
        resolutionFor_ = info.model;
        if (info.model) resolution_ = info.model->scene.resolution;
    }
    const ImVec2 display = ImGui::GetIO().DisplaySize;
    ImGui::SetNextWindowPos(ImVec2(0.0f, 0.0f), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(width(display.x), display.y), ImGuiCond_Always);
    ImGui::PushStyleVar(ImGuiStyleVar_WindowRounding, 0.0f);
    const bool open = ImGui::Begin("Vantage", nullptr,
                                   ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                                       ImGuiWindowFlags_NoSavedSettings);
    ImGui::PopStyleVar();
    if (open) {
        wrappedColored(kDimColor, "psi(x) = min of phi on [x_o, x]  (Tsai, Cheng, Osher, Burchard & Sapiro 2004)");
        if (info.terrain) {
            terrainSections(info, edit, act, path_, cellEdit_, editingCell_);
        } else {
            sceneSection(info, act, path_, resolution_);
            observerSection(info, edit, act, observerEdit_, editingObserver_);
            visibilitySection(info, edit, act);
            layersSection(info, edit);
        }
        timingsSection(info);
        screenshotSection(info, edit, act);
        if (!info.terrain) colormapSection(info, edit);
        if (ImGui::CollapsingHeader("View")) {
            if (ImGui::Button("Home (H)")) act.homeView = true;
            ImGui::SameLine();
            if (ImGui::Button("Fit (F)")) act.fitView = true;
            wrappedColored(kDimColor, "left drag: orbit (2D: pan); right/middle or shift+left drag: pan; wheel: zoom; "
                                      "Tab: hide / show this panel");
        }
    }
    ImGui::End();
    return act;
}

}  // namespace vantage::gui
