#include "app/gui/panel.h"

#include "app/gui/panel_widgets.h"
#include "app/render/colormap.h"

#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cstdio>
#include <vector>

namespace vantage::gui {

void wrappedColored(const ImVec4& c, const std::string& text) {
    ImGui::PushStyleColor(ImGuiCol_Text, c);
    ImGui::TextWrapped("%s", text.c_str());
    ImGui::PopStyleColor();
}

void solvingProgress(double solvingMs, double expectedMs) {
    char overlay[64];
    std::snprintf(overlay, sizeof overlay, "solving... %.0f ms", solvingMs);
    const float frac = expectedMs > 0.0 ? float(std::min(0.95, solvingMs / expectedMs)) : 0.5f;
    ImGui::ProgressBar(frac, ImVec2(-1.0f, 0.0f), overlay);
}

namespace {

void fileSection(const PanelInfo& info, PanelActions& act, std::string& path) {
    if (!ImGui::CollapsingHeader("Open", ImGuiTreeNodeFlags_DefaultOpen)) return;
    ImGui::SetNextItemWidth(-60.0f);
    bool enter = ImGui::InputTextWithHint("##file", "scene.json, DEM (.tif .hgt .asc .png) or mesh (.obj .ply .stl .off)", &path,
                                          ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    if ((ImGui::Button("Open") || enter) && !path.empty()) act.openFile = path;
    ImGui::TextColored(kDimColor, "or drop a scene, raster or mesh file on the window");
    if (ImGui::Button("3D city")) act.loadDefault3D = true;
    ImGui::SameLine();
    if (ImGui::Button("2D")) act.loadDefault2D = true;
    ImGui::SameLine();
    if (ImGui::Button("Terrain")) act.loadDefaultTerrain = true;
    ImGui::SameLine();
    if (ImGui::Button("City DSM")) act.loadDefaultCity = true;
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("The default city surface model (300 x 300 cells of 1 m)");
    if (info.loading) {
        ImGui::TextColored(kWarnColor, "loading %s ... %.1f s", info.loadingWhat.c_str(), info.loadingMs / 1000.0);
        // A load that takes over a second shows its stage (the window stays live: loads run on
        // the mode's worker).
        if (!info.loadingProgress.stage.empty() && info.loadingMs > 1000.0) {
            char overlay[96];
            std::snprintf(overlay, sizeof overlay, "%s ...", info.loadingProgress.stage.c_str());
            ImGui::ProgressBar(float(std::clamp(info.loadingProgress.fraction, 0.0, 1.0)), ImVec2(-1.0f, 0.0f), overlay);
        }
    }
    if (!info.openError.empty()) wrappedColored(kErrorColor, info.openError);
}

// Every layer the mode registered: a checkbox, its description as a tooltip, its options below.
void layersSection(ViewMode& mode) {
    if (!ImGui::CollapsingHeader("Layers", ImGuiTreeNodeFlags_DefaultOpen)) return;
    for (const auto& layer : mode.layers().all()) {
        ImGui::PushID(layer.get());
        const std::string label(layer->name());
        ImGui::Checkbox(label.c_str(), &layer->visible);
        if (!layer->description().empty() && ImGui::IsItemHovered())
            ImGui::SetTooltip("%s", std::string(layer->description()).c_str());
        if (layer->visible) {
            ImGui::Indent();
            layer->drawOptions();
            ImGui::Unindent();
        }
        ImGui::PopID();
    }
}

void colormapSection(ViewMode& mode, render::RenderSettings& s) {
    if (!mode.usesColormap() || !ImGui::CollapsingHeader("Colour map")) return;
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
    if (s.autoRange) {
        render::RenderSettings automatic = s;
        s.range = mode.viewSetup(automatic).range;
    }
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
        fileSection(info, act, path_);
        if (info.mode) {
            info.mode->drawPanel(act.mode);
            if (info.extraSections) info.extraSections();
            layersSection(*info.mode);
        } else {
            ImGui::TextUnformatted("nothing loaded yet");
        }
        timingsSection(info);
        screenshotSection(info, edit, act);
        if (info.mode) colormapSection(*info.mode, *edit.settings);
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
